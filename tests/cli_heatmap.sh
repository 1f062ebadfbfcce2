#!/bin/sh
# tests/cli_heatmap.sh — facerender eval --heatmap: the picture's size, its colours against
# the colour map for analytic distances (a plane fitted exactly, then moved along its
# normal), the scale bar, and bad input (exit codes, messages, nothing left behind).
. "$(dirname "$0")/cli_lib.sh"
PIX=${BUILD:-build}/pngpix
expect_exit() { expect "$@"; } # expect_exit NAME CODE PATTERN OUTPUT COMMAND...: code, stderr, no OUTPUT
if [ ! -x "$PIX" ]; then skip "heatmap ($PIX is not built)"; exit 0; fi

# viridis (matplotlib's table) at t = 0, 1/8, ..., 1: the colour a distance t * max must get.
viridis() { # viridis T: "R G B" in 0..255
  awk -v t="$1" 'BEGIN {
    split("0.267004 0.282327 0.229739 0.172719 0.127568 0.157851 0.369214 0.678489 0.993248", R)
    split("0.004874 0.140926 0.322361 0.448791 0.566949 0.683765 0.788888 0.863742 0.906157", G)
    split("0.329415 0.457517 0.545706 0.557885 0.550556 0.501686 0.382914 0.189503 0.143936", B)
    x = t * 8; i = int(x); if (i > 7) i = 7; f = x - i
    printf "%.4f %.4f %.4f\n", 255 * (R[i+1] + (R[i+2] - R[i+1]) * f),
      255 * (G[i+1] + (G[i+2] - G[i+1]) * f), 255 * (B[i+1] + (B[i+2] - B[i+1]) * f) }'
}
# colour_is NAME PNG T: every face pixel away from the edges is a grey shade (0.2..1) of
# viridis(T), to within 2.5 levels (8-bit rounding of colour and shade), and there are many.
colour_is() {
  name=$1 png=$2 t=$3
  set -- $(viridis "$t")
  "$PIX" "$png" 0 0 512 512 3 | awk -v r="$1" -v g="$2" -v b="$3" '
    { s = ($3 * r + $4 * g + $5 * b) / (r * r + g * g + b * b)
      e = sqrt(($3 - s * r) ^ 2 + ($4 - s * g) ^ 2 + ($5 - s * b) ^ 2)
      if (e > emax) emax = e; if (n == 0 || s < smin) smin = s; if (s > smax) smax = s; n++ }
    END { printf "%d pixels, off the colour by up to %.2f, shade %.3f..%.3f\n", n, emax, smin, smax
          exit !(n > 100000 && emax <= 2.5 && smin >= 0.2 && smax <= 1.0) }' >"$T/col"
  if [ $? -eq 0 ]; then ok "$name ($(cat "$T/col"))"; else no "$name: $(cat "$T/col")"; fi
}

# A plane z = 0 (0.2 x 0.2, rows top down, columns from the subject's right): a bicubic
# B-spline reproduces it exactly, so the fitted mask lies on every sample.
awk 'BEGIN { R = 40; C = 50; print "facespline-grid 1"; print "size " R " " C
  for (g = 0; g < R; g++) for (h = 0; h < C; h++)
    printf "%.17g %.17g 0\n", -0.1 + 0.2 * h / (C - 1), 0.1 - 0.2 * g / (R - 1) }' >"$T/plane.fsg"
check plane_is_fitted $FR fit "$T/plane.fsg" -o "$T/plane.fsm" --smooth 0
# The same mask moved by 0.004 along z: every sample is 0.004 from it.
awk '$1 == "cp" { $6 = $6 + 0.004 } { print }' "$T/plane.fsm" >"$T/moved.fsm"

check heatmap_is_written $FR eval "$T/plane.fsm" "$T/plane.fsg" --heatmap "$T/exact.png"
[ "$(head -c 8 "$T/exact.png" | od -An -c | tr -d ' ')" = '211PNG\r\n032\n' ] &&
  ok heatmap_is_a_png || no heatmap_is_a_png
[ "$("$PIX" "$T/exact.png")" = "672 512" ] && ok heatmap_is_672_by_512 || no "heatmap_is_672_by_512 ($("$PIX" "$T/exact.png"))"
grep -q '^max_closest ' "$T/out" && ok heatmap_keeps_the_error_figures || no heatmap_keeps_the_error_figures
colour_is exact_fit_is_the_zero_colour_everywhere "$T/exact.png" 0

check heatmap_of_the_moved_mask $FR eval "$T/moved.fsm" "$T/plane.fsg" --heatmap "$T/moved.png" --heatmap-max 0.008
colour_is moved_by_half_the_maximum_is_the_middle_colour "$T/moved.png" 0.5
check heatmap_scale_of_a_quarter $FR eval "$T/moved.fsm" "$T/plane.fsg" --heatmap "$T/q.png" --heatmap-max 0.016 --quiet
colour_is moved_by_a_quarter_of_the_maximum_is_the_quarter_colour "$T/q.png" 0.25
[ ! -s "$T/err" ] && ok quiet_prints_nothing_on_stderr || no quiet_prints_nothing_on_stderr
# Without --heatmap-max the scale ends at the 99th percentile: here 0.004, the top colour.
check heatmap_default_scale $FR eval "$T/moved.fsm" "$T/plane.fsg" --heatmap "$T/d.png"
grep -q ' to 0.004 (yellow), the 99th percentile' "$T/err" && ok default_scale_is_the_99th_percentile ||
  { no default_scale_is_the_99th_percentile; sed 's/^/  /' "$T/err"; }
colour_is default_scale_puts_the_distance_at_the_top "$T/d.png" 1
# Ten samples of the 2000 (0.5 %) lifted by 0.05: the 99th percentile stays 0.004.
awk 'NR > 2 && (NR - 3) % 200 == 17 { $3 = 0.05 } { print }' "$T/plane.fsg" >"$T/outliers.fsg"
check heatmap_with_outliers $FR eval "$T/moved.fsm" "$T/outliers.fsg" --heatmap "$T/o.png"
grep -q ' to 0.004 (yellow), the 99th percentile' "$T/err" && ok outliers_do_not_set_the_scale ||
  { no outliers_do_not_set_the_scale; sed 's/^/  /' "$T/err"; }
grep -q '^max_closest  0.04' "$T/out" && ok outliers_are_the_largest_distance || no outliers_are_the_largest_distance

# The scale bar: its ramp runs from the colour of 0 (bottom) to that of the maximum (top).
bar() { "$PIX" "$T/moved.png" 530 "$1" 531 $(($1 + 1)) 0 | awk '{ print $3, $4, $5 }'; }
near() { # near "R G B" "R G B": within one level
  echo "$1 $2" | awk '{ exit !(($1-$4)^2 <= 1 && ($2-$5)^2 <= 1 && ($3-$6)^2 <= 1) }'
}
near "$(bar 476)" "$(viridis 0)" && ok scale_bar_starts_at_the_zero_colour || no "scale_bar_starts_at_the_zero_colour ($(bar 476))"
near "$(bar 36)" "$(viridis 1)" && ok scale_bar_ends_at_the_top_colour || no "scale_bar_ends_at_the_top_colour ($(bar 36))"
# Tick labels: dark pixels right of the ramp, at the bottom tick (0) and the top (0.008).
[ "$("$PIX" "$T/moved.png" 560 462 672 490 0 | awk '$3 < 60' | wc -l)" -gt 20 ] &&
  ok scale_bar_has_a_label_at_zero || no scale_bar_has_a_label_at_zero
[ "$("$PIX" "$T/moved.png" 560 22 672 50 0 | awk '$3 < 60' | wc -l)" -gt 20 ] &&
  ok scale_bar_has_a_label_at_the_top || no scale_bar_has_a_label_at_the_top

# A face: the synthetic scan and its fit (metres), drawn with its default scale.
$FR synth -o "$T/face.fsg" --rows 60 --cols 70 2>/dev/null
$FR fit "$T/face.fsg" -o "$T/face.fsm" >/dev/null 2>&1
check heatmap_of_a_face $FR eval "$T/face.fsm" "$T/face.fsg" --heatmap "$T/face.png"
cmp -s "$T/face.png" "$T/exact.png" && no face_draws_another_picture || ok face_draws_another_picture

# Missing samples are left out (the background shows through): the picture differs from the
# full grid's, and a grid with no sample at all is refused.
$FR synth -o "$T/holes.fsg" --rows 60 --cols 70 --missing 0.3 2>/dev/null
check heatmap_with_missing_samples $FR eval "$T/face.fsm" "$T/holes.fsg" --heatmap "$T/holes.png"
[ "$("$PIX" "$T/holes.png" 0 0 512 512 0 | wc -l)" -lt "$("$PIX" "$T/face.png" 0 0 512 512 0 | wc -l)" ] &&
  ok missing_samples_leave_holes || no missing_samples_leave_holes
awk 'BEGIN { print "facespline-grid 1"; print "size 10 10"; for (i = 0; i < 100; i++) print "nan" }' >"$T/empty.fsg"
expect_exit scan_without_samples_is_refused 1 "no valid sample" "$T/x.png" \
  $FR eval "$T/plane.fsm" "$T/empty.fsg" --heatmap "$T/x.png"

# Bad input: usage errors exit 2, failures 1; the output is never left behind.
expect_exit heatmap_needs_a_value 2 "needs a value" "$T/none" $FR eval "$T/plane.fsm" "$T/plane.fsg" --heatmap
expect_exit heatmap_max_must_be_positive 2 "not a positive number" "$T/x.png" \
  $FR eval "$T/plane.fsm" "$T/plane.fsg" --heatmap "$T/x.png" --heatmap-max 0
expect_exit heatmap_max_must_be_a_number 2 "not a positive number" "$T/x.png" \
  $FR eval "$T/plane.fsm" "$T/plane.fsg" --heatmap "$T/x.png" --heatmap-max nan
expect_exit heatmap_max_needs_heatmap 2 "sets the scale of --heatmap" "$T/x.png" \
  $FR eval "$T/plane.fsm" "$T/plane.fsg" --heatmap-max 1
expect_exit heatmap_is_not_for_fit 2 "unknown option '--heatmap'" "$T/x.png" \
  $FR fit "$T/plane.fsg" -o "$T/x.fsm" --heatmap "$T/x.png"
expect_exit heatmap_cannot_overwrite_its_scan 2 "plane.fsg" "$T/none" \
  $FR eval "$T/plane.fsm" "$T/plane.fsg" --heatmap "$T/plane.fsg"
[ "$(head -n 1 "$T/plane.fsg")" = "facespline-grid 1" ] && ok scan_is_untouched || no scan_is_untouched
expect_exit missing_mask_is_named 1 "nomask.fsm" "$T/x.png" \
  $FR eval "$T/nomask.fsm" "$T/plane.fsg" --heatmap "$T/x.png"
printf 'facespline-grid 1\nsize 2 2\n0 0 0\n' >"$T/short.fsg"
expect_exit truncated_scan_is_named 1 "short.fsg" "$T/x.png" \
  $FR eval "$T/plane.fsm" "$T/short.fsg" --heatmap "$T/x.png"
expect_exit missing_folder_is_refused_before_the_work 2 "no/x.png" "$T/no/x.png" \
  $FR eval "$T/plane.fsm" "$T/plane.fsg" --heatmap "$T/no/x.png"
# A mask 1 away from the plane (several times its size): fitted to another scan, or in other units.
awk '$1 == "cp" { $6 = $6 + 1 } { print }' "$T/plane.fsm" >"$T/far.fsm"
expect_exit mask_of_another_scan_is_refused 1 "does not lie on" "$T/x.png" \
  $FR eval "$T/far.fsm" "$T/plane.fsg" --heatmap "$T/x.png"
# Every heatmap above, written or refused, left no temporary (.NAME.XXXXXX) in the folder.
no_temp no_temporary_file_is_left "$T"
