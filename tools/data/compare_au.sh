#!/bin/sh
# tools/data/compare_au.sh A.fau B.fau — per action unit of A that B also defines, how the
# two control-point displacement fields compare (face-frame units): the direction cosine
# sum(a . b) / (|a| |b|) over every control point of either (a missing one is zero), the
# magnitude ratio |b| / |a| (|.| the root of the sum of squares over the net), and the
# largest single displacement of each. A bilateral AU (12) of one table is compared with
# the sum of the other's halves (12L + 12R) where only those exist.
[ $# -eq 2 ] || { echo "usage: $0 A.fau B.fau" >&2; exit 2; }
awk '
FNR == 1 { t++ }
$1 == "au" { au = $2; ids[t, au] = 1; order[t, ++n[t]] = au }
$1 == "cp" { for (k = 1; k <= 3; k++) v[t, au, $2 SUBSEP $3, k] += $(k + 3); cps[$2 SUBSEP $3] = 1 }
function has(tab, id) { return ((tab, id) in ids) }
function val(tab, id, cp, k) {
    if (has(tab, id)) return v[tab, id, cp, k]
    if (has(tab, id "L") || has(tab, id "R")) return v[tab, id "L", cp, k] + v[tab, id "R", cp, k]
    return 0
}
function present(tab, id) { return has(tab, id) || has(tab, id "L") || has(tab, id "R") }
END {
    printf "%-5s %8s %8s %10s %10s\n", "AU", "cosine", "|B|/|A|", "max |A|", "max |B|"
    for (i = 1; i <= n[1]; i++) {
        id = order[1, i]
        if (!present(2, id)) continue
        dot = na = nb = ma = mb = 0
        for (cp in cps) {
            sa = sb = 0
            for (k = 1; k <= 3; k++) {
                a = val(1, id, cp, k); b = val(2, id, cp, k)
                dot += a * b; na += a * a; nb += b * b; sa += a * a; sb += b * b
            }
            if (sa > ma) ma = sa
            if (sb > mb) mb = sb
        }
        if (na > 0 && nb > 0)
            printf "%-5s %8.3f %8.3f %10.4f %10.4f\n", id, dot / sqrt(na * nb), sqrt(nb / na), sqrt(ma), sqrt(mb)
    }
}' "$1" "$2"
