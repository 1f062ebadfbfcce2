#!/bin/sh
# tests/cli_register.sh — fit --param registered and --write-template end to end: the
# template a pinned fit writes reads back, a head registered to its own template fits as
# pinned, and bad templates and option mistakes are refused naming the file, line and
# field, with nothing written.
. "$(dirname "$0")/cli_lib.sh"

check synth_face $FR synth -o "$T/face.fsg" --rows 120 --cols 130 --landmarks "$T/face.fsl"
check write_template $FR fit "$T/face.fsg" -o "$T/pinned.fsm" --landmarks "$T/face.fsl" --write-template "$T/face.fst" --json
head -n 2 "$T/face.fst" | tr '\n' ' ' | grep -q '^facespline-template 1 lattice 51 66 0.2 $' && ok template_header || no template_header
[ "$(grep -c '^node ' "$T/face.fst")" -gt 841 ] && ok template_has_most_nodes || no template_has_most_nodes
check fit_registered $FR fit "$T/face.fsg" -o "$T/reg.fsm" --landmarks "$T/face.fsl" --param registered --template "$T/face.fst" --json
grep -q '"param": "registered"' "$T/out" && ok fit_json_says_registered || no fit_json_says_registered
# the head is its own template (to the file's 6 decimals): the masks agree within 1e-4 of the
# head's size, 1.2 units across
d=$(grep '^cp ' "$T/pinned.fsm" >"$T/a"; grep '^cp ' "$T/reg.fsm" >"$T/b"; paste -d ' ' "$T/a" "$T/b" |
  awk '{ n = NF / 2; for (k = 4; k <= 6; k++) { e = $k - $(k + n); e = e < 0 ? -e : e; if (e > m) m = e } } END { print m + 0 }')
awk -v d="$d" 'BEGIN { exit !(d < 1e-4) }' && ok own_template_changes_nothing || no "own_template_changes_nothing ($d)"

# bad_template NAME PATTERN FILE: a registered fit with FILE as its template fails (exit 1),
# stderr matching PATTERN, nothing written
bad_template() {
  expect "$1" 1 "$2" "$T/x.fsm" \
    $FR fit "$T/face.fsg" -o "$T/x.fsm" --landmarks "$T/face.fsl" --param registered --template "$3"
}
expect template_only_with_registered 2 "applies to registered parameters" "$T/x.fsm" \
  $FR fit "$T/face.fsg" -o "$T/x.fsm" --landmarks "$T/face.fsl" --param pinned --template "$T/face.fst"
bad_template missing_template "nothere.fst" "$T/nothere.fst"
sed '1s/template/tempel/' "$T/face.fst" >"$T/magic.fst"
bad_template template_bad_magic "magic.fst:1: magic" "$T/magic.fst"
sed '2s/.*/lattice 51 66 0.25/' "$T/face.fst" >"$T/lattice.fst"
bad_template template_other_lattice "lattice.fst:2: lattice" "$T/lattice.fst"
sed '5s/^node \([0-9]*\) \([0-9]*\) [^ ]*/node \1 \2 nan/' "$T/face.fst" >"$T/nan.fst"
bad_template template_nan "nan.fst:5: position" "$T/nan.fst"
sed '7s/ [^ ]*$/ 3.0/' "$T/face.fst" >"$T/normal.fst"
bad_template template_normal_not_unit "normal.fst:7: normal" "$T/normal.fst"
{ cat "$T/face.fst"; sed -n 4p "$T/face.fst"; } >"$T/twice.fst"
expect template_node_twice 1 "twice.fst:$(($(wc -l <"$T/face.fst") + 1)): node" "$T/x.fsm" \
  $FR fit "$T/face.fsg" -o "$T/x.fsm" --landmarks "$T/face.fsl" --param registered --template "$T/twice.fst"
head -n 40 "$T/face.fst" >"$T/few.fst"
bad_template template_too_few_nodes "few.fst" "$T/few.fst"
: >"$T/empty.fst"
bad_template template_empty "empty.fst" "$T/empty.fst"
expect au_learn_template_only_with_registered 2 "applies to registered parameters" "$T/x.fau" \
  $FR au learn --neutral nothere.obj --shape 1=nothere.obj -o "$T/x.fau" --param pinned --template "$T/face.fst"
# a pinned fit that fails after its points (a grid whose top 30 rows are holes: the first
# knot span holds no sample, --smooth 0) writes neither the mask nor the template, which
# is written with the mask
awk 'NR >= 4 && NR < 4 + 30 * 130 { print "nan"; next } { print }' "$T/face.fsg" >"$T/holes.fsg"
expect failed_fit_writes_no_template 1 "holes.fsg: u span" "$T/holes.fst" \
  $FR fit "$T/holes.fsg" -o "$T/holes.fsm" --landmarks "$T/face.fsl" --smooth 0 --write-template "$T/holes.fst"
[ ! -e "$T/holes.fsm" ] && ok failed_fit_writes_no_mask || no failed_fit_writes_no_mask
# the template is an output: it may not overwrite an input
expect write_template_is_not_an_input 2 "face.fsl" "$T/face.fsm2" \
  $FR fit "$T/face.fsg" -o "$T/face.fsm2" --landmarks "$T/face.fsl" --write-template "$T/face.fsl"
no_temp no_temporary_files_left "$T"
