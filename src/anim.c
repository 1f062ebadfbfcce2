/* src/anim.c — keyframe sequences (facespline-seq 1) and sampling. */
#include <assert.h>
#include <math.h>
#include <string.h>

#include "facespline/anim.h"
#include "text_int.h"

const char *fsp_ease_name(fsp_ease e)
{
    switch (e) {
    case FSP_EASE_SMOOTH: return "smooth";
    case FSP_EASE_HOLD: return "hold";
    default: return "linear";
    }
}

fsp_real fsp_ease_apply(fsp_ease e, fsp_real s)
{
    if (s <= 0)
        return 0;
    if (s >= 1)
        return 1;
    switch (e) {
    case FSP_EASE_SMOOTH: return s * s * (3 - 2 * s);
    case FSP_EASE_HOLD: return 0;
    default: return s;
    }
}

static int word_is(const char *w, size_t n, const char *s)
{
    return strlen(s) == n && memcmp(w, s, n) == 0;
}

/* One key line after "key": TIME, then an expression or "au" with lists, then an ease. */
static fsp_result parse_key(fspi_text *t, fsp_key *key, const fsp_au_table *table,
                            fsp_diag *diag)
{
    const char *w;
    size_t n;
    fsp_result res;
    fsp_real time;
    const char *at;
    fsp_au_weights_clear(&key->weights);
    key->ease = FSP_EASE_LINEAR;
    at = t->lp;
    if ((res = fspi_text_real(t, &time, "key time", diag)) != FSP_OK)
        return res;
    if (time < 0 || time > FSP_SEQ_TIME_MAX) {
        t->lp = at;
        return fspi_text_fail(t, diag, FSP_E_RANGE, "key time",
                             "%g is outside 0..%g seconds", time, FSP_SEQ_TIME_MAX);
    }
    key->time = time;
    at = t->lp;
    if (!fspi_text_word(t, &w, &n))
        return fspi_text_fail(t, diag, FSP_E_SYNTAX, "key", "expected an expression or 'au'");
    if (word_is(w, n, "au")) {
        int nlists = 0;
        for (;;) {
            fsp_diag d2;
            const char *lw;
            size_t ln;
            at = t->lp;
            if (!fspi_text_word(t, &lw, &ln))
                break;
            if (word_is(lw, ln, "linear") || word_is(lw, ln, "smooth") || word_is(lw, ln, "hold")) {
                t->lp = at;
                break;
            }
            /* "12=1, 1=0.5": a comma ending a word separates it from the next word */
            if (ln > 1 && lw[ln - 1] == ',' && !fspi_text_line_done(t))
                ln--;
            memset(&d2, 0, sizeof d2);
            res = fsp_au_weights_parse(&key->weights, table, lw, ln, &d2);
            if (res != FSP_OK) {
                t->lp = lw + (d2.column > 0 ? d2.column - 1 : 0);
                return fspi_text_fail(t, diag, res, "key au", "%s", d2.message);
            }
            nlists++;
        }
        if (!nlists)
            return fspi_text_fail(t, diag, FSP_E_SYNTAX, "key au", "expected ID=W,ID=W");
    } else {
        char name[FSP_NAME_MAX];
        if (n >= sizeof name || (memcpy(name, w, n), name[n] = '\0',
                                 fsp_au_weights_add_expr(&key->weights, table, name, 1.0) != FSP_OK)) {
            t->lp = at;
            return fspi_text_fail(t, diag, FSP_E_UNKNOWN_NAME, "key expr",
                                 "key: '%s' is not an expression of the AU table", t->word);
        }
    }
    at = t->lp;
    if (fspi_text_word(t, &w, &n)) {
        if (word_is(w, n, "linear"))
            key->ease = FSP_EASE_LINEAR;
        else if (word_is(w, n, "smooth"))
            key->ease = FSP_EASE_SMOOTH;
        else if (word_is(w, n, "hold"))
            key->ease = FSP_EASE_HOLD;
        else {
            t->lp = at;
            return fspi_text_fail(t, diag, FSP_E_SYNTAX, "key ease",
                                 "'%s' is not linear, smooth or hold", t->word);
        }
    }
    return fspi_text_line_end(t, "key", diag);
}

/* As fsp_au_table_read: a checking pass first, so a failed read leaves `seq` untouched
 * and the reader needs only one key of scratch. */
static fsp_result parse(fsp_seq *out, const char *buf, size_t len, const fsp_au_table *table,
                        fsp_diag *diag)
{
    fspi_text t;
    fsp_result res;
    fsp_key key;
    int fps = 0, nkeys = 0, fps_line = 0;
    fsp_real last = 0;
    fspi_text_init(&t, buf, len);
    if ((res = fspi_text_header(&t, "facespline-seq", 1, diag)) != FSP_OK)
        return res;
    while (fspi_text_next_line(&t)) {
        if (fspi_text_accept(&t, "fps")) {
            if (fps)
                return fspi_text_fail(&t, diag, FSP_E_DUPLICATE, "fps",
                                     "given twice (first on line %d)", fps_line);
            if (nkeys)
                return fspi_text_fail(&t, diag, FSP_E_ORDER, "fps", "must come before the keys");
            if ((res = fspi_text_int(&t, 1, FSP_SEQ_FPS_MAX, &fps, "fps", diag)) != FSP_OK)
                return res;
            if ((res = fspi_text_line_end(&t, "fps", diag)) != FSP_OK)
                return res;
            fps_line = t.line;
        } else if (fspi_text_accept(&t, "key")) {
            if (!fps)
                return fspi_text_fail(&t, diag, FSP_E_MISSING, "fps", "must come before the keys");
            if ((res = parse_key(&t, &key, table, diag)) != FSP_OK)
                return res;
            if (nkeys > 0 && !(key.time > last)) {
                t.lp = t.line_start;
                return fspi_text_fail(&t, diag, FSP_E_ORDER, "key time",
                                     "%g is not later than the key before (%g)",
                                     key.time, last);
            }
            if (nkeys >= FSP_SEQ_KEYS_MAX)
                return fspi_text_fail(&t, diag, FSP_E_TOO_LARGE, "key", "more than %d keys",
                                     FSP_SEQ_KEYS_MAX);
            if (out)
                out->key[nkeys] = key;
            last = key.time;
            nkeys++;
        } else {
            const char *w;
            size_t n;
            fspi_text_word(&t, &w, &n);
            t.lp = w;
            return fspi_text_fail(&t, diag, FSP_E_SYNTAX, "keyword",
                                 "unknown keyword '%s' (fps, key)", t.word);
        }
    }
    if (!fps)
        return fspi_diag_fail(diag, FSP_E_MISSING, t.line, "fps", "the sequence has no fps line");
    if (!nkeys)
        return fspi_diag_fail(diag, FSP_E_MISSING, t.line, "key", "the sequence has no key");
    if (out) {
        out->fps = fps;
        out->nkeys = nkeys;
    }
    return FSP_OK;
}

fsp_result fsp_seq_read(fsp_seq *seq, const char *buf, size_t len, const fsp_au_table *table,
                        fsp_diag *diag)
{
    fsp_result res;
    assert(seq && table && (buf || len == 0));
    if (!buf)
        buf = "";
    res = parse(NULL, buf, len, table, diag);
    if (res != FSP_OK)
        return res;
    return parse(seq, buf, len, table, diag);
}

fsp_real fsp_seq_duration(const fsp_seq *seq)
{
    return seq->nkeys ? seq->key[seq->nkeys - 1].time : 0;
}

int fsp_seq_frame_count(const fsp_seq *seq)
{
    return (int)floor(fsp_seq_duration(seq) * seq->fps + 1e-9) + 1;
}

void fsp_seq_sample_time(fsp_au_weights *out, const fsp_seq *seq, fsp_real time)
{
    int lo = 0, hi, a;
    const fsp_key *k0, *k1;
    fsp_real s;
    assert(seq->nkeys > 0);
    if (!(time > seq->key[0].time)) {
        *out = seq->key[0].weights;
        return;
    }
    if (time >= seq->key[seq->nkeys - 1].time) {
        *out = seq->key[seq->nkeys - 1].weights;
        return;
    }
    /* the last key at or before `time` */
    hi = seq->nkeys - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (seq->key[mid].time <= time)
            lo = mid;
        else
            hi = mid;
    }
    k0 = &seq->key[lo];
    k1 = &seq->key[lo + 1];
    if (time == k0->time || k0->ease == FSP_EASE_HOLD) {
        *out = k0->weights;
        return;
    }
    s = fsp_ease_apply(k0->ease, (time - k0->time) / (k1->time - k0->time));
    for (a = 0; a < FSP_AU_MAX; a++)
        out->w[a] = (1 - s) * k0->weights.w[a] + s * k1->weights.w[a];
}

void fsp_seq_sample(fsp_au_weights *out, const fsp_seq *seq, int frame)
{
    fsp_seq_sample_time(out, seq, (fsp_real)frame / (fsp_real)seq->fps);
}
