/* include/facespline/anim.h — keyframe sequences of AU intensities (facespline-seq 1) and
 * sampling them at any frame. See facespline-au(5).
 *
 *     facespline-seq 1
 *     fps 24
 *     key 0    neutral
 *     key 0.5  happiness smooth
 *     key 1.25 au 12L=1,45=0.5 hold
 *     key 2    neutral
 *
 * A key gives the intensities of every AU of a table at TIME seconds: an expression of the
 * table, or `au` and a list ID=W,ID=W (several words allowed). EASE (linear, the default;
 * smooth; hold) says how the intensities go from this key to the next one: linear
 * interpolation, smoothstep 3s^2 - 2s^3 (zero slope at both keys), or holding this key's
 * values until the next key. Before the first key and after the last the sequence holds
 * the end values. Keys are resolved against the table when read. */
#ifndef FACESPLINE_ANIM_H
#define FACESPLINE_ANIM_H

#include <stddef.h>

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/facs.h"

#define FSP_SEQ_KEYS_MAX 128
#define FSP_SEQ_FPS_MAX 1000
#define FSP_SEQ_TIME_MAX 86400.0  /* seconds */

typedef enum fsp_ease { FSP_EASE_LINEAR, FSP_EASE_SMOOTH, FSP_EASE_HOLD } fsp_ease;

typedef struct fsp_key {
    fsp_real time;              /* seconds, strictly increasing */
    fsp_ease ease;              /* from this key to the next */
    fsp_au_weights weights;     /* one per AU of the table the sequence was read with */
} fsp_key;

/* About 70 KB: allocate it statically or on the heap. */
typedef struct fsp_seq {
    int fps;
    int nkeys;
    fsp_key key[FSP_SEQ_KEYS_MAX];
} fsp_seq;

/* The name of an ease ("linear", "smooth", "hold"). */
const char *fsp_ease_name(fsp_ease e);

/* Reads `facespline-seq 1`, resolving expressions and AU identifiers in `table`. `fps N`
 * (1..FSP_SEQ_FPS_MAX) must come before the first key and is required. Errors (diag names
 * line and field): FSP_E_MAGIC / FSP_E_VERSION, FSP_E_SYNTAX, FSP_E_NOT_FINITE,
 * FSP_E_RANGE (fps, a negative or too large time), FSP_E_ORDER (a key not later than the
 * one before), FSP_E_DUPLICATE (fps twice), FSP_E_UNKNOWN_NAME (an expression or AU not in
 * the table), FSP_E_TOO_LARGE (more than FSP_SEQ_KEYS_MAX keys), FSP_E_MISSING (no fps or
 * no key). On failure `seq` is left as it was. */
fsp_result fsp_seq_read(fsp_seq *seq, const char *buf, size_t len, const fsp_au_table *table,
                        fsp_diag *diag);

/* The duration in seconds (the time of the last key). */
fsp_real fsp_seq_duration(const fsp_seq *seq);
/* Frames to render: floor(duration * fps) + 1 (frame f is at time f / fps). */
int fsp_seq_frame_count(const fsp_seq *seq);

/* The intensities at `time` seconds. At a key's time the result is that key's weights
 * exactly. */
void fsp_seq_sample_time(fsp_au_weights *out, const fsp_seq *seq, fsp_real time);
/* The intensities at frame `frame` (time frame / fps). */
void fsp_seq_sample(fsp_au_weights *out, const fsp_seq *seq, int frame);

/* The interpolation parameter an ease gives for s in [0, 1] (hold: 0 for s < 1). */
fsp_real fsp_ease_apply(fsp_ease e, fsp_real s);

#endif
