#!/bin/sh
# tests/cli_gltf_validator.sh — the exported glTF and GLB (synthetic face, fitted, one morph
# target per AU, textured) pass the Khronos glTF validator with no errors. Runs where node
# is present: the gltf-validator package is taken from GLTF_VALIDATOR, or from
# build/node/node_modules, where the test installs it with npm when it is missing
# (npm install --prefix build/node gltf-validator); prints `skip` when neither works.
FR=${FACERENDER:-build/facerender}
V=${GLTF_VALIDATOR:-build/node/node_modules/gltf-validator}
if ! command -v node >/dev/null 2>&1; then echo "skip gltf_validator (node is not installed)"; exit 0; fi
if [ ! -f "$V/package.json" ] && [ -z "$GLTF_VALIDATOR" ] && command -v npm >/dev/null 2>&1; then
  # node is here but the validator is not: fetch it into build/ (never into the sources)
  timeout 180 npm install --prefix build/node --no-audit --no-fund --silent gltf-validator >/dev/null 2>&1 || true
fi
if [ ! -f "$V/package.json" ]; then echo "skip gltf_validator (no $V: npm install --prefix build/node gltf-validator)"; exit 0; fi
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
$FR synth -o "$T/face.fsg" --rows 90 --cols 90 --landmarks "$T/face.fsl" >/dev/null 2>&1
/usr/bin/printf '\211\120\116\107\015\012\032\012\000\000\000\015\111\110\104\122\000\000\000\002\000\000\000\002\010\002\000\000\000\375\324\232\163\000\000\000\026\111\104\101\124\170\234\143\370\337\340\160\140\101\002\203\202\103\102\303\202\003\000\054\341\006\040\226\175\101\145\000\000\000\000\111\105\116\104\256\102\140\202' >"$T/skin.png"
$FR fit "$T/face.fsg" -o "$T/face.fsm" --landmarks "$T/face.fsl" --texture "$T/skin.png" >/dev/null 2>&1 || { echo "not ok gltf_validator_fit"; exit 1; }
# The sanitizer pass of `make check` runs the first case only: the format is the same.
$FR fit "$T/face.fsg" -o "$T/refined.fsm" --landmarks "$T/face.fsl" --refine mouth,eyes >/dev/null 2>&1 || { echo "not ok gltf_validator_fit_refined"; exit 1; }
# coarse grids too, where the holes are cut inside a cell or two (2 x 2: each hole inside one triangle)
cases="face.glb:--morph-targets arkit.gltf:--morph-targets:--names:arkit:--expr:fear plain.glb:--au:12=1 coarse.glb:--morph-targets:--resolution:11:14 tiny.glb:--resolution:2:2"
[ -n "$FSP_SANITIZED" ] && cases="face.glb:--morph-targets"
for c in $cases; do
  args=$(echo "$c" | tr ':' ' ')
  set -- $args; f=$1; shift
  m=face.fsm; case $f in coarse.glb) m=refined.fsm ;; esac
  if ! $FR export "$T/$m" -o "$T/$f" "$@" 2>"$T/err"; then echo "not ok gltf_validator_export_$f"; cat "$T/err"; continue; fi
  if node tests/tools/gltf_check.js "$T/$f" "$V" >"$T/rep" 2>&1; then
    echo "ok gltf_validator_passes_$f ($(grep '^validator' "$T/rep"))"
  else
    echo "not ok gltf_validator_passes_$f"; sed 's/^/  /' "$T/rep"
  fi
done

# Fran, the real Cyberware scan, with her colour texture embedded in a GLB
if [ -z "$FSP_SANITIZED" ] && [ -f data/fran/fran_cut.vtk ]; then
  $FR import data/fran/fran_cut.vtk --axis 0 0 --texture data/fran/fran_cut.png --rows 49 --cols 45 -o "$T/fran.fsg" >/dev/null 2>&1
  # The texture the fitted (s, t) address: the scan's colours, laid out as the grid.
  if $FR fit "$T/fran.fsg" -o "$T/fran.fsm" --landmarks data/fran/fran.fsl --texture-out fran_texture.png >/dev/null 2>&1 &&
     $FR export "$T/fran.fsm" -o "$T/fran.glb" --morph-targets --names arkit --expr happiness 2>"$T/err" &&
     node tests/tools/gltf_check.js "$T/fran.glb" "$V" >"$T/rep" 2>&1 && grep -a -q '"mimeType":"image/png"' "$T/fran.glb"; then
    echo "ok gltf_validator_passes_textured_fran.glb ($(grep '^validator' "$T/rep"))"
  else
    echo "not ok gltf_validator_passes_textured_fran.glb"; sed 's/^/  /' "$T/err" "$T/rep" 2>/dev/null
  fi
fi
