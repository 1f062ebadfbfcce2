#!/bin/sh
# tests/cli_param_default.sh — registered parameters as the default of pinned fits: fit
# --landmarks, eval --landmarks and au learn register to the built-in template without a
# path, and it is the tree's data/share/ict.fst (the same mask to the byte as naming the
# file); --param pinned skips the registration (a different mask, "pinned" in --json);
# --template overrides the built-in one (a head against its own template: the pinned mask
# within 1e-4, the property tests/cli_register.sh checks for --param registered); where
# the default registration refuses a head (a point in a hole wider than the frame's
# search), the fit is the pinned one to the byte and --json says why, while --param
# registered makes it an error naming the point, with nothing written.
. "$(dirname "$0")/cli_lib.sh"

check synth_face $FR synth -o "$T/face.fsg" --rows 120 --cols 130 --landmarks "$T/face.fsl"

check fit_default $FR fit "$T/face.fsg" -o "$T/def.fsm" --landmarks "$T/face.fsl" --json
grep -q '"param": "registered", "template": "built-in", "registration": {' "$T/out" &&
  ok fit_json_says_registered_to_the_built_in_template || no fit_json_says_registered_to_the_built_in_template
check fit_text_default $FR fit "$T/face.fsg" -o "$T/def2.fsm" --landmarks "$T/face.fsl"
grep -q '^template     the built-in template (data/share/ict.fst)$' "$T/out" &&
  ok fit_report_names_the_built_in_template || no fit_report_names_the_built_in_template

# the built-in template is data/share/ict.fst: naming the file gives the same mask
check fit_named_template $FR fit "$T/face.fsg" -o "$T/named.fsm" --landmarks "$T/face.fsl" \
  --param registered --template data/share/ict.fst --json
grep -q '"template": "data/share/ict.fst"' "$T/out" && ok fit_json_names_the_template || no fit_json_names_the_template
cmp -s "$T/def.fsm" "$T/named.fsm" && ok built_in_template_is_data_share_ict_fst || no built_in_template_is_data_share_ict_fst

# --param pinned: no registration
check fit_pinned $FR fit "$T/face.fsg" -o "$T/pin.fsm" --landmarks "$T/face.fsl" --param pinned --json
grep -q '"param": "pinned", "path"' "$T/out" && ok fit_pinned_json_says_pinned || no fit_pinned_json_says_pinned
! grep -q '"template"\|"registration"\|"param_note"' "$T/out" && ok fit_pinned_json_has_no_registration \
  || no fit_pinned_json_has_no_registration
cmp -s "$T/def.fsm" "$T/pin.fsm" && no default_differs_from_pinned || ok default_differs_from_pinned
# --write-template writes a pinned fit's head: pinned by default there
check write_template $FR fit "$T/face.fsg" -o "$T/wt.fsm" --landmarks "$T/face.fsl" --write-template "$T/face.fst" --json
grep -q '"param": "pinned"' "$T/out" && cmp -s "$T/wt.fsm" "$T/pin.fsm" && ok write_template_fits_pinned \
  || no write_template_fits_pinned
expect write_template_not_registered 2 "writes the template of a pinned fit" "$T/x.fsm" \
  $FR fit "$T/face.fsg" -o "$T/x.fsm" --landmarks "$T/face.fsl" --param registered --write-template "$T/x.fst"

# --template overrides: the head against its own template fits as pinned (within 1e-4 of
# its size, 1.2 units across), unlike against the built-in one
check fit_own_template $FR fit "$T/face.fsg" -o "$T/own.fsm" --landmarks "$T/face.fsl" --template "$T/face.fst" --json
grep -q '"param": "registered", "template": ' "$T/out" && ok own_template_json || no own_template_json
cp_diff() { # the largest coordinate difference of two masks' control points
  grep '^cp ' "$1" >"$T/a"; grep '^cp ' "$2" >"$T/b"; paste -d ' ' "$T/a" "$T/b" |
    awk '{ n = NF / 2; for (k = 4; k <= 6; k++) { e = $k - $(k + n); e = e < 0 ? -e : e; if (e > m) m = e } } END { print m + 0 }'
}
d=$(cp_diff "$T/pin.fsm" "$T/own.fsm")
awk -v d="$d" 'BEGIN { exit !(d < 1e-4) }' && ok template_overrides_the_built_in_one || no "template_overrides_the_built_in_one ($d)"
d=$(cp_diff "$T/pin.fsm" "$T/def.fsm")
awk -v d="$d" 'BEGIN { exit !(d > 1e-3) }' && ok built_in_template_moves_the_mask || no "built_in_template_moves_the_mask ($d)"
expect template_with_pinned_is_usage 2 "applies to registered parameters only" "$T/x.fsm" \
  $FR fit "$T/face.fsg" -o "$T/x.fsm" --landmarks "$T/face.fsl" --param pinned --template "$T/face.fst"
expect template_without_points_is_usage 2 "applies to registered parameters only" "$T/x.fsm" \
  $FR fit "$T/face.fsg" -o "$T/x.fsm" --template "$T/face.fst"

# eval with --landmarks measures as fit does by default: registered
check eval_default $FR eval "$T/def.fsm" "$T/face.fsg" --landmarks "$T/face.fsl" --json
grep -q '"param": "registered", "template": "built-in"' "$T/out" && ok eval_default_is_registered || no eval_default_is_registered

# the fallback: the right eye in a hole wider than the registration's search round a point
# (12 samples each way); the pinned warp needs no skin there
awk 'NR <= 3 { print; next } { i = NR - 4; r = int(i / 130); c = i % 130
  if ((r - re) ^ 2 + (c - ce) ^ 2 <= 20 ^ 2) print "nan"; else print }' \
  re="$(awk '$1 == "right_eye" { print $2 }' "$T/face.fsl")" ce="$(awk '$1 == "right_eye" { print $3 }' "$T/face.fsl")" \
  "$T/face.fsg" >"$T/hole.fsg"
[ "$(grep -c '^nan$' "$T/hole.fsg")" -gt 1000 ] && ok hole_made || no hole_made
check fit_hole_default $FR fit "$T/hole.fsg" -o "$T/hdef.fsm" --landmarks "$T/face.fsl" --json
grep -q '"param": "pinned", "param_note": "registration refused: right_eye: no valid sample within 12 samples' "$T/out" &&
  ok fallback_json_says_pinned_and_why || no fallback_json_says_pinned_and_why
grep -q 'warning: .*face.fsl: registration refused: right_eye: .*; pinned parameters instead' "$T/err" &&
  ok fallback_warns || no fallback_warns
check fit_hole_pinned $FR fit "$T/hole.fsg" -o "$T/hpin.fsm" --landmarks "$T/face.fsl" --param pinned --quiet
cmp -s "$T/hdef.fsm" "$T/hpin.fsm" && ok fallback_is_the_pinned_fit || no fallback_is_the_pinned_fit
$FR fit "$T/hole.fsg" -o "$T/hq.fsm" --landmarks "$T/face.fsl" --quiet >/dev/null 2>"$T/err"
[ ! -s "$T/err" ] && ok fallback_quiet_says_nothing || no fallback_quiet_says_nothing
expect registered_asked_for_refuses 1 "face.fsl: right_eye: no valid sample within 12 samples" "$T/x.fsm" \
  $FR fit "$T/hole.fsg" -o "$T/x.fsm" --landmarks "$T/face.fsl" --param registered

# au learn: registered by default, to the built-in template (the shipped neutral, moved
# up: an AU the parameters do not change, so the tables agree whatever they are)
N=data/ict/generic_neutral_mesh.obj.gz
S="--rows 100 --cols 100 --detector geometric --quiet"
gzip -dc $N | awk '$1 == "v" { $3 += 0.5 } { print }' >"$T/up.obj"
# shellcheck disable=SC2086
check au_learn_default $FR au learn --neutral $N --shape "1=$T/up.obj" -o "$T/def.fau" $S
grep -q 'parameters registered to the built-in template (data/share/ict.fst): feature cost' "$T/out" &&
  ok au_learn_default_is_registered || no au_learn_default_is_registered
# shellcheck disable=SC2086
check au_learn_named $FR au learn --neutral $N --shape "1=$T/up.obj" -o "$T/named.fau" $S --template data/share/ict.fst
grep -q 'parameters registered to data/share/ict.fst' "$T/out" && cmp -s "$T/def.fau" "$T/named.fau" &&
  ok au_learn_built_in_template_is_the_file || no au_learn_built_in_template_is_the_file
# shellcheck disable=SC2086
check au_learn_pinned $FR au learn --neutral $N --shape "1=$T/up.obj" -o "$T/pin.fau" $S --param pinned
! grep -q 'parameters registered\|parameters pinned' "$T/out" && ok au_learn_pinned_registers_nothing \
  || no au_learn_pinned_registers_nothing
# shellcheck disable=SC2086
expect au_learn_template_with_pinned_is_usage 2 "applies to registered parameters only" "$T/x.fau" \
  $FR au learn --neutral $N --shape "1=$T/up.obj" -o "$T/x.fau" $S --param pinned --template data/share/ict.fst
no_temp no_temporary_files_left "$T"
