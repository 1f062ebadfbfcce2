# facespline — see config.mk for the knobs, README.md for the two commands.
include config.mk

# B is the build folder; the sanitizer pass of `make check` uses $(B)/san.
B = build
# WERROR is empty for `make` and -Werror for `make check`.
WERROR =
# EXTRA is added to every compile and link (the sanitizer pass sets it).
EXTRA =

CORE_SRC   = $(wildcard src/*.c) $(wildcard src/clip/*.c)
RENDER_SRC = $(wildcard src/render/*.c)
TOOLC_SRC  = $(wildcard tools/common/*.c)
FEAT_SRC   = $(wildcard tools/features/*.c)
# The C++ of the tools: only the dlib wrapper, when config.mk finds dlib.
FEATXX_SRC = $(if $(DLIB_CFLAGS),tools/features/dlib_detect.cc)
TOOL_SRC   = $(wildcard tools/*.c)
BENCH_SRC  = $(wildcard bench/*.c)
KIT_SRC    = $(wildcard bench/kit/*.c)
TEST_SRC   = $(wildcard tests/test_*.c)
TUTIL_SRC  = $(wildcard tests/util/*.c)
FUZZ_SRC   = $(wildcard tests/fuzz/fuzz_*.c)
HEADERS    = include/facespline.h $(wildcard include/facespline/*.h)
MAN1       = $(wildcard man/*.1)
MAN3       = $(wildcard man/*.3)
MAN5       = $(wildcard man/*.5)

obj = $(patsubst %.c,$(B)/obj/%.o,$(1))

CORE_LIB   = $(B)/libfacespline.a
RENDER_LIB = $(B)/libfacespline-render.a
# Program support (files, messages, timing) every tool, benchmark and test may use; no
# library beyond the core.
TOOLC_LIB  = $(B)/libfsptool.a
# facerender's features (export, import, images), which need the renderer's libraries.
FEAT_LIB   = $(B)/libfacerender.a
# What the features link beyond the renderer: libjpeg-turbo (JPEG textures).
FEAT_LIBS  = $(FEAT_LIB) $(JPEG_LIBS) $(DLIB_LIBS)
# clipkit: the polyhedra, line sets and oracle clipbench and tests/test_clip.c share.
KIT_LIB    = $(B)/libclipkit.a
FACERENDER = $(B)/facerender
BENCHES    = $(patsubst bench/%.c,$(B)/%,$(BENCH_SRC))
TESTS      = $(patsubst tests/%.c,$(B)/%,$(TEST_SRC))
FUZZERS    = $(patsubst tests/fuzz/%.c,$(B)/%,$(FUZZ_SRC))

ALL_CFLAGS = $(CFLAGS) $(WERROR) $(EXTRA) $(CPPFLAGS) -MMD -MP
# Tools, benchmarks and tests may use POSIX (clock_gettime, rename, isatty); the core may not.
POSIX = -D_POSIX_C_SOURCE=200809L
TOOL_CFLAGS = $(POSIX) -Itools/common -Itools/features
OUT_CFLAGS = $(TOOL_CFLAGS) $(PNG_CFLAGS) $(OSMESA_CFLAGS) $(EXR_CFLAGS) $(ZLIB_CFLAGS) $(JPEG_CFLAGS)
# The renderer and what it links; OUT_LIBS adds the core.
RENDER_LIBS = $(RENDER_LIB) $(EXR_LIBS) $(PNG_LIBS) $(ZLIB_LIBS) $(LOAD_LIBS)
OUT_LIBS = $(RENDER_LIBS) $(CORE_LIB) -lm -lpthread

all: $(CORE_LIB) $(RENDER_LIB) $(FACERENDER) $(BENCHES)

# Rebuild everything when the compiler or its flags change.
$(B)/flags: FORCE
	@mkdir -p $(B)
	@echo '$(CC) $(ALL_CFLAGS) $(LDFLAGS)' | cmp -s - $@ || echo '$(CC) $(ALL_CFLAGS) $(LDFLAGS)' > $@

$(B)/obj/src/render/%.o: src/render/%.c $(B)/flags
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) $(OSMESA_CFLAGS) $(PNG_CFLAGS) $(EXR_CFLAGS) -c $< -o $@
$(B)/obj/src/render/gl_load.o: ALL_CFLAGS += -DFSPI_OSMESA_SONAME='"$(OSMESA_SONAME)"'

$(B)/obj/src/%.o: src/%.c $(B)/flags
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -c $< -o $@

# Tests compile without the renderer's packages: no header of theirs needs them.
$(B)/obj/tests/%.o: tests/%.c $(B)/flags
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) $(TOOL_CFLAGS) -Itests/util $(CMOCKA_CFLAGS) -c $< -o $@

# Program support needs no package beyond libc.
$(B)/obj/tools/common/%.o: tools/common/%.c $(B)/flags
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) $(TOOL_CFLAGS) -c $< -o $@

$(B)/obj/%.o: %.c $(B)/flags
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) $(OUT_CFLAGS) -c $< -o $@

$(B)/obj/%.o: %.cc $(B)/flags
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS) $(WERROR) $(EXTRA) -MMD -MP -Itools/features $(DLIB_PKG_CFLAGS) -c $< -o $@
$(B)/obj/tools/features/detect.o: OUT_CFLAGS += $(DLIB_CFLAGS)
# dlib's face detector serialised once here (tools/data/gen_face_detector.cc): reading the
# bytes takes milliseconds where dlib's own decompression takes 0.3 s of CPU at each start.
# The generator runs once: built with -O0 and no debug information (6.6 s of CPU and a
# 0.5 s run, against 9.8 s and 0.3 s with -O2 -g), it writes the same bytes.
$(B)/gen/face_detector.inc: tools/data/gen_face_detector.cc $(B)/flags
	@mkdir -p $(@D)
	$(CXX) -O0 -Wall -Wextra $(DLIB_PKG_CFLAGS) $< -o $(B)/gen/gen_face_detector $(DLIB_LIBS)
	$(B)/gen/gen_face_detector >$@.tmp && mv $@.tmp $@
# FACE_INC is where dlib_detect.cc finds it: the sanitizer pass takes check-build's (the
# same bytes: the detector's data, whatever the flags) rather than compiling the generator
# again (10 s of CPU).
FACE_INC = $(B)/gen/face_detector.inc
$(B)/obj/tools/features/dlib_detect.o: $(FACE_INC)
$(B)/obj/tools/features/dlib_detect.o: CXXFLAGS += -I$(dir $(FACE_INC))

# The default registration template (fit and au learn's --param registered without
# --template) compiled into the tools as the bytes of data/share/ict.fst, so an installed
# facerender, one run from the tree and a copied binary find the same template; made from
# the file at each build, never a copy of it.
$(B)/gen/ict_fst.inc: data/share/ict.fst
	@mkdir -p $(@D)
	od -An -v -tx1 $< | sed 's/ *\([0-9a-f][0-9a-f]\)/0x\1,/g' >$@.tmp && mv $@.tmp $@
$(B)/obj/tools/features/template.o: $(B)/gen/ict_fst.inc
$(B)/obj/tools/features/template.o: OUT_CFLAGS += -I$(B)/gen

$(CORE_LIB): $(call obj,$(CORE_SRC))
	@rm -f $@
	$(AR) rcs $@ $^
$(RENDER_LIB): $(call obj,$(RENDER_SRC))
	@rm -f $@
	$(AR) rcs $@ $^
$(TOOLC_LIB): $(call obj,$(TOOLC_SRC))
	@rm -f $@
	$(AR) rcs $@ $^
$(FEAT_LIB): $(call obj,$(FEAT_SRC)) $(patsubst %.cc,$(B)/obj/%.o,$(FEATXX_SRC))
	@rm -f $@
	$(AR) rcs $@ $^
$(KIT_LIB): $(call obj,$(KIT_SRC))
	@rm -f $@
	$(AR) rcs $@ $^

$(FACERENDER): $(call obj,$(TOOL_SRC)) $(FEAT_LIB) $(TOOLC_LIB) $(RENDER_LIB) $(CORE_LIB)
	$(CC) $(EXTRA) $(LDFLAGS) -o $@ $(call obj,$(TOOL_SRC)) $(FEAT_LIBS) $(TOOLC_LIB) $(OUT_LIBS)

# Each benchmark and test links what it uses: the core, program support (and, for tests,
# tests/util and cmocka) by default; USES adds libraries. A test of the core alone, such
# as test_bspline, builds without the renderer's -dev packages
# (tests/check_test_deps.sh keeps it so).
$(B)/renderbench: USES = $(RENDER_LIBS) $(OSMESA_LIBS)
$(B)/renderbench: $(RENDER_LIB)
$(B)/landmarkbench: USES = $(FEAT_LIBS) $(RENDER_LIBS)
$(B)/landmarkbench: $(FEAT_LIB) $(RENDER_LIB)
$(B)/refinebench: USES = $(FEAT_LIBS) $(RENDER_LIBS)
$(B)/refinebench: $(FEAT_LIB) $(RENDER_LIB)
$(B)/clipbench: USES = $(KIT_LIB) $(QHULL_LIBS) $(EMBREE_LIBS)
$(B)/clipbench: $(KIT_LIB)
$(B)/obj/bench/clipbench.o: OUT_CFLAGS += $(EMBREE_CFLAGS)
$(BENCHES): $(B)/%: $(B)/obj/bench/%.o $(TOOLC_LIB) $(CORE_LIB)
	$(CC) $(EXTRA) $(LDFLAGS) -o $@ $< $(USES) $(TOOLC_LIB) $(CORE_LIB) -lm -lpthread

$(B)/obj/tests/test_render.o: TOOL_CFLAGS += $(PNG_CFLAGS) $(EXR_CFLAGS)
$(B)/obj/tests/test_import.o: TOOL_CFLAGS += $(ZLIB_CFLAGS)
$(B)/obj/tests/test_image.o: TOOL_CFLAGS += $(ZLIB_CFLAGS) $(JPEG_CFLAGS)
$(B)/test_render: USES = $(RENDER_LIBS) $(OSMESA_LIBS)
$(B)/test_render: $(RENDER_LIB)
$(B)/test_export: USES = $(FEAT_LIBS)
$(B)/test_export: $(FEAT_LIB)
$(B)/test_scanner $(B)/test_import $(B)/test_image $(B)/test_landmark_detect $(B)/test_detect: USES = $(FEAT_LIBS) $(RENDER_LIBS)
$(B)/test_scanner $(B)/test_import $(B)/test_image $(B)/test_landmark_detect $(B)/test_detect: $(FEAT_LIB) $(RENDER_LIB)
# test_fit_mouth links facerender's own object of tools/fit_mouth.c (in no library)
$(B)/obj/tests/test_fit_mouth.o: TOOL_CFLAGS += -Itools
$(B)/test_fit_mouth: USES = $(call obj,tools/fit_mouth.c) $(FEAT_LIBS) $(RENDER_LIBS)
$(B)/test_fit_mouth: $(call obj,tools/fit_mouth.c) $(FEAT_LIB) $(RENDER_LIB)
# test_fit_eyes likewise, with tools/fit_eyes.c
$(B)/test_fit_eyes: USES = $(call obj,tools/fit_eyes.c tools/fit_mouth.c) $(FEAT_LIBS) $(RENDER_LIBS)
$(B)/test_fit_eyes: $(call obj,tools/fit_eyes.c tools/fit_mouth.c) $(FEAT_LIB) $(RENDER_LIB)
$(B)/obj/tests/test_fit_eyes.o: TOOL_CFLAGS += -Itools
$(B)/test_clip $(B)/test_clip_counts: USES = $(KIT_LIB) $(QHULL_LIBS)
$(B)/test_clip $(B)/test_clip_counts: $(KIT_LIB)
$(B)/test_%: $(B)/obj/tests/test_%.o $(call obj,$(TUTIL_SRC)) $(TOOLC_LIB) $(CORE_LIB)
	$(CC) $(EXTRA) $(LDFLAGS) -o $@ $< $(call obj,$(TUTIL_SRC)) $(USES) $(TOOLC_LIB) $(CORE_LIB) $(CMOCKA_LIBS) -lm

# Fuzz targets: with gcc a deterministic mutation driver (run by `make check`);
# `make fuzz` builds them with clang's libFuzzer instead.
$(B)/fuzz_%: $(B)/obj/tests/fuzz/fuzz_%.o $(B)/obj/tests/fuzz/driver.o $(CORE_LIB)
	$(CC) $(EXTRA) $(LDFLAGS) -o $@ $^ -lm

# pngpix: the pixels of a PNG as text, for the CLI tests (tests/cli_heatmap.sh).
PNGPIX = $(B)/pngpix
$(PNGPIX): $(B)/obj/tests/tools/pngpix.o $(RENDER_LIB) $(CORE_LIB)
	$(CC) $(EXTRA) $(LDFLAGS) -o $@ $< $(RENDER_LIBS) $(CORE_LIB) -lm

tests: $(TESTS) $(FUZZERS) $(FACERENDER) $(BENCHES) $(PNGPIX)
# What tests/run.sh runs: the suites, fuzz drivers, facerender and the two benchmarks the
# CLI scripts call (the sanitizer pass builds only these; check-build builds them all).
run-progs: $(TESTS) $(FUZZERS) $(FACERENDER) $(PNGPIX) $(B)/clipbench $(B)/enginebench

# The facerender of a build without dlib (tests/check_nodlib.sh): this build's objects, but
# detect.c compiled again without FSP_HAVE_DLIB and no dlib wrapper, so it costs one compile
# and a link rather than a second build (only detect.c reads FSP_HAVE_DLIB; check_nodlib.sh
# checks with a dry run that `make DLIB=no` gives the same commands' dlib-free shape).
NODLIB_FEAT = $(filter-out $(B)/obj/tools/features/detect.o,$(call obj,$(FEAT_SRC))) $(B)/obj/nodlib/detect.o
$(B)/obj/nodlib/detect.o: tools/features/detect.c $(B)/flags
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) $(OUT_CFLAGS) -c $< -o $@
$(B)/nodlib/facerender: $(call obj,$(TOOL_SRC)) $(NODLIB_FEAT) $(TOOLC_LIB) $(RENDER_LIB) $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(EXTRA) $(LDFLAGS) -o $@ $(call obj,$(TOOL_SRC)) $(NODLIB_FEAT) $(JPEG_LIBS) $(TOOLC_LIB) $(OUT_LIBS)

# `make check`: -Werror build, every suite, the clip suites with the SIMD path capped at
# AVX2 and at portable (FSP_CLIP_SIMD), the suites again under ASan + UBSan,
# headers on their own, the core's symbols, the libraries' exports (public or fspi_), the
# core's tests building without the renderer's packages, the man pages, and the core's
# suites on the generic vector-extension code aarch64 runs (check-vecext). The sanitizer
# build also takes the plain-C fallback of the portable Cyrus-Beck path
# (-DFSP_NO_VECTOR_EXT), so every version of that path is tested.
# The six parts below are independent targets, run side by side with JOBS jobs (config.mk:
# the number of cores; `make -jN check` gives N instead), each part's output printed in
# one piece when it ends (--output-sync) and kept in $(B)/check/PART.log; the last lines
# are each part's result, with its wall seconds. tests/run.sh runs JOBS suites at a time
# within its part too, so the cores stay busy when the sanitizer pass is the last part
# still running, and starts the slowest suites first (RUN_FIRST in tests/run.sh).
# What keeps it short without losing what a part is for (docs/testing.md, "Where the time
# goes"): the sanitizer pass builds only what tests/run.sh runs (run-progs: no benchmark
# but the two the CLI scripts call); check-clip-simd runs test_clip at AVX2 only, since
# check-vecext runs it on the portable path (its build has no other) and clipbench at both
# caps; the no-dlib facerender of check-static reuses this build's objects (one compile
# of detect.c); the sanitizer build reuses its serialised dlib detector (FACE_INC); the
# CLI scripts source one prologue (tests/cli_lib.sh), which makes a run several scripts
# check once (shared); dlib's accuracy
# cases run in the plain pass, the sanitizer pass keeps one small case (Fran's grid) and
# the error paths (docs/testing.md, "What runs where"); check-vecext's suites reuse this
# build's objects but those that read FSP_NO_SSE or FSP_NO_AVX2.
CHECK_PARTS = check-tests check-clip-simd check-memcheck check-static check-san check-vecext
check:
	@$(MAKE) $(if $(filter -j%,$(MAKEFLAGS)),,-j$(JOBS)) --output-sync=target $(CHECK_PARTS)
	@echo "== make check: every part passed"
	@for p in $(CHECK_PARTS); do printf '%-16s %5s s  %s\n' "$$p" "$$(cat $(B)/check/$$p.time)" "$$(tail -n 1 $(B)/check/$$p.log)"; done

# Runs a part's commands into $(B)/check/PART.log, then prints the log; fails as they do
# (no comma in the commands: call would split them). $(B)/check/PART.time gets their wall
# seconds (the part's own build, for check-san and check-vecext, not counted).
check_log = mkdir -p $(B)/check && t0=$$(date +%s) && ( $(1) ) >$(B)/check/$@.log 2>&1; st=$$?; \
  echo $$(( $$(date +%s) - t0 )) >$(B)/check/$@.time; cat $(B)/check/$@.log; exit $$st

# make check's builds take G=-g1 (config.mk): line tables, so valgrind's and the
# sanitizers' reports keep their files and lines, without the variable records nothing in
# the checks reads (the same code: -g does not change it); from scratch this build took 66 s
# of CPU where -g took 75. check-static's install and no-dlib build, check-vecext and
# `make memcheck` pass the same, so none of them rebuilds for other flags.
check-build:
	$(MAKE) WERROR=-Werror G=-g1 tests
check-tests: check-build
	@$(call check_log,sh tests/run.sh $(B) $(JOBS))
check-clip-simd: check-build
	@$(call check_log,sh tests/check_clip_simd.sh $(B))
check-memcheck: check-build
	@$(call check_log,sh tests/memcheck.sh $(B))
check-static: check-build
	@$(call check_log,set -e; \
	  sh tests/check_headers.sh "$(CC) $(CPPFLAGS) $(WARN) -Werror" $(HEADERS); \
	  sh tests/check_core_symbols.sh $(CORE_LIB); \
	  sh tests/check_exports.sh "$(CC) $(CPPFLAGS)" $(CORE_LIB) $(RENDER_LIB); \
	  sh tests/check_test_deps.sh "$(MAKE)"; \
	  sh tests/check_man.sh man/*.[0-9]; \
	  sh tests/check_links.sh README.md docs/*.md; \
	  sh tests/check_install.sh "$(MAKE) WERROR=-Werror G=-g1"; \
	  sh tests/check_nodlib.sh "$(MAKE) WERROR=-Werror G=-g1" $(B); \
	  echo "static checks passed: headers; symbols; exports; test deps; man pages; links; install; no-dlib build")
# The sanitizer build is its own folder; it takes only dlib's serialised detector from
# check-build's (FACE_INC above). -g1 (line tables, no variable records): the reports keep
# their files and lines, UBSan's come from the instrumentation itself, and the build takes
# 91 s of CPU where -g took 114 (the dlib wrapper 31 s where it took 42).
check-san: check-build
	$(MAKE) B=$(B)/san WERROR=-Werror EXTRA="$(SANFLAGS) -DFSP_NO_VECTOR_EXT" OPT="-O1 -g1" \
	  $(if $(FEATXX_SRC),FACE_INC=$(B)/gen/face_detector.inc) run-progs
	@$(call check_log,FSP_SANITIZED=1 sh tests/run.sh $(B)/san $(JOBS))

# The core's suites of the code aarch64 runs, on this machine: the vector extensions'
# generic code without SSE intrinsics in the tessellator (-DFSP_NO_SSE) and the clip
# module without its x86 paths (-DFSP_NO_AVX2: the portable path in vector extensions
# only), the suites in $(B)/vecext.
# Only the files that read FSP_NO_SSE or FSP_NO_AVX2 (VECEXT_SRC: tess.c, the clip module,
# test_clip.c; src/clip/clip_int.h is theirs alone) are compiled again, into
# $(B)/obj/vecext; the suites link them with check-build's other objects (as the no-dlib
# facerender does), not a second build. The part fails if another file reads them.
VECEXT_TESTS = test_tess test_mask test_bspline test_clip test_clip_counts test_facs test_anim
VECEXT_SRC = src/tess.c $(wildcard src/clip/*.c) tests/test_clip.c
VX = $(B)/vecext
VECEXT_CORE = $(filter-out $(call obj,$(VECEXT_SRC)),$(call obj,$(CORE_SRC))) $(patsubst %.c,$(B)/obj/vecext/%.o,$(filter src/%,$(VECEXT_SRC)))
$(B)/obj/vecext/src/%.o: src/%.c $(B)/flags
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -DFSP_NO_SSE -DFSP_NO_AVX2 -c $< -o $@
$(B)/obj/vecext/tests/%.o: tests/%.c $(B)/flags
	@mkdir -p $(@D)
	$(CC) $(ALL_CFLAGS) -DFSP_NO_SSE -DFSP_NO_AVX2 $(TOOL_CFLAGS) -Itests/util $(CMOCKA_CFLAGS) -c $< -o $@
$(VX)/libfacespline.a: $(VECEXT_CORE)
	@mkdir -p $(@D)
	@rm -f $@
	$(AR) rcs $@ $^
$(VX)/test_clip $(VX)/test_clip_counts: USES = $(KIT_LIB) $(QHULL_LIBS)
$(VX)/test_clip $(VX)/test_clip_counts: $(KIT_LIB)
$(VX)/test_clip: $(B)/obj/vecext/tests/test_clip.o
$(VECEXT_TESTS:%=$(VX)/%): $(VX)/%: $(call obj,$(TUTIL_SRC)) $(TOOLC_LIB) $(VX)/libfacespline.a
	$(CC) $(EXTRA) $(LDFLAGS) -o $@ $(if $(filter test_clip,$*),$(B)/obj/vecext/tests/test_clip.o,$(B)/obj/tests/$*.o) \
	  $(call obj,$(TUTIL_SRC)) $(USES) $(TOOLC_LIB) $(VX)/libfacespline.a $(CMOCKA_LIBS) -lm
$(filter-out $(VX)/test_clip,$(VECEXT_TESTS:%=$(VX)/%)): $(VX)/%: $(B)/obj/tests/%.o
check-vecext: check-build
	@f=$$(grep -l -E 'FSP_NO_(SSE|AVX2)' $(CORE_SRC) $(TEST_SRC) $(TUTIL_SRC) $(KIT_SRC) $(wildcard src/*.h src/clip/*.h include/facespline/*.h) | \
	  grep -v -x -F "$$(printf '%s\n' $(VECEXT_SRC) src/clip/clip_int.h)"); \
	  [ -z "$$f" ] || { echo "check-vecext: $$f read FSP_NO_SSE or FSP_NO_AVX2: add them to VECEXT_SRC"; exit 1; }
	$(MAKE) WERROR=-Werror G=-g1 $(VECEXT_TESTS:%=$(VX)/%)
	@$(call check_log,RUN_ONLY="$(VECEXT_TESTS)" sh tests/run.sh $(VX) $(JOBS))

# `make core`: libfacespline.a alone (libc and libm only), e.g. with a cross compiler:
#   make B=build/aarch64 CC=aarch64-linux-gnu-gcc AR=aarch64-linux-gnu-ar core
core: $(CORE_LIB)

# `make memcheck`: the subset of CLI runs of tests/memcheck.sh under valgrind (skipped
# when valgrind is not installed); `make check` runs it too.
memcheck:
	$(MAKE) WERROR=-Werror G=-g1 $(FACERENDER) $(B)/clipbench
	sh tests/memcheck.sh $(B)

# `make coverage`: the suite on a gcov build in $(B)/cov; the last line is the line
# coverage of src/ (the core and the renderer) as lcov counts it.
coverage:
	$(MAKE) B=$(B)/cov WERROR=-Werror EXTRA="--coverage" OPT="-O0 -g" tests
	find $(B)/cov -name '*.gcda' -delete
	sh tests/run.sh $(B)/cov > $(B)/cov/run.log 2>&1 || { tail -n 3 $(B)/cov/run.log; exit 1; }
	tail -n 1 $(B)/cov/run.log
	lcov -q --capture --directory $(B)/cov/obj/src --output-file $(B)/cov/all.info 2>/dev/null
	lcov -q --extract $(B)/cov/all.info '$(CURDIR)/src/*' --output-file $(B)/cov/src.info
	@lcov --summary $(B)/cov/src.info 2>&1 | sed -n 's/^ *lines\.*: \([0-9.]*%\) (\([0-9]*\) of \([0-9]*\) lines)/coverage: src\/ lines \1 (\2 of \3)/p'

# `make check-cross`: the core with each cross compiler of CROSS (config.mk), -Werror, in
# its own build folder, and its symbols checked with that target's nm; then, where
# qemu-user has the target (qemu-aarch64, qemu-arm), the core's suites CROSS_TESTS built
# with that compiler, linked statically, and CROSS_RUN of them run under it. Debian has no
# cmocka for those targets without multiarch: they build against tests/cross/cmocka.h, a
# runner with cmocka's calls and summary lines. CROSS_RUN is all of them: measured under
# qemu-aarch64 (CPU seconds, FSP_SANITIZED=1), test_fit takes 32.1 of the 40.6 (1.4 here),
# test_tess 3.5, test_facs 1.4, every other below 0.7; leaving out the suites outside the
# numerics (param, scan, synth, landmark, mesh: 1.4 s) would save 3 % and lose the only
# run of their code on these CPUs, and test_fit is numerics.
CROSS_TESTS = test_bspline test_solve test_mask test_tess test_fit test_facs test_anim \
              test_text test_param test_scan test_synth test_landmark test_mesh test_clip_counts
CROSS_RUN = $(CROSS_TESTS)
# The targets side by side (JOBS of them, or make's -jN), each one's output in one piece:
# one after the other, one core idled while the other ran each target's test_fit.
check-cross:
	@$(MAKE) $(if $(filter -j%,$(MAKEFLAGS)),,-j$(JOBS)) --output-sync=target $(CROSS:%=check-cross-%)
$(CROSS:%=check-cross-%): check-cross-%:
	@t=$*; echo "== $$t"; \
	  $(MAKE) B=$(B)/$$t CC=$$t-gcc AR=$$t-ar WERROR=-Werror LDFLAGS=-static core || exit 1; \
	  NM=$$t-nm sh tests/check_core_symbols.sh $(B)/$$t/libfacespline.a || exit 1; \
	  q=qemu-$${t%%-*}; \
	  if ! command -v $$q >/dev/null 2>&1; then echo "skip: the core's suites on $$t ($$q is not installed)"; exit 0; fi; \
	  $(MAKE) B=$(B)/$$t CC=$$t-gcc AR=$$t-ar WERROR=-Werror CMOCKA_CFLAGS=-Itests/cross CMOCKA_LIBS= QHULL_LIBS= \
	    LDFLAGS=-static $(CROSS_TESTS:%=$(B)/$$t/%) || exit 1; \
	  RUN_ONLY="$(CROSS_RUN)" RUN_WRAP=$$q FSP_SANITIZED=1 sh tests/run.sh $(B)/$$t $(JOBS) >$(B)/$$t/check.log 2>&1; st=$$?; \
	  grep -E '^(==|\[  (FAILED|SKIPPED) \]|failing:|slowest:)' $(B)/$$t/check.log; tail -n 1 $(B)/$$t/check.log; \
	  [ $$st -eq 0 ]

# `make mutate`: each mutation of tests/mutations.txt applied alone to a scratch copy of
# the tree ($(B)/mutate/tree), the suites it names built and run there; prints
# "mutate: N of M caught" and the mutations missed or whose search string no longer
# matches. MUTATE=PATTERN runs only the mutations whose name contains it. Slow: not part
# of `make check`.
mutate:
	JOBS=$(JOBS) sh tests/mutate.sh $(B) tests/mutations.txt

bench: $(BENCHES)
	@for b in $(BENCHES); do echo "== $$b"; $$b || exit 1; done

demo:
	@sh tools/install-deps.sh $(DEBS)
	$(MAKE) all
	$(FACERENDER) demo -o demo

fuzz:
	$(MAKE) B=$(B)/libfuzzer CC=clang EXTRA="-fsanitize=fuzzer-no-link,address,undefined" $(B)/libfuzzer/libfacespline.a
	@for f in $(FUZZ_SRC); do n=$$(basename $$f .c); \
	  echo "== $$n"; \
	  clang $(CPPFLAGS) -fsanitize=fuzzer,address,undefined -g -O1 $$f $(B)/libfuzzer/libfacespline.a -lm -o $(B)/libfuzzer/$$n || exit 1; \
	  mkdir -p $(B)/libfuzzer/corpus-$$n; \
	  $(B)/libfuzzer/$$n -max_total_time=$${FUZZ_SECONDS:-60} $(B)/libfuzzer/corpus-$$n tests/fuzz/seeds/$$n || exit 1; \
	done

# The dlib wrapper's reader of the shape-model file (C++, needs dlib): seeded with the
# head of the installed model, which is not shipped (FSP_DLIB_MODEL names another), and
# with tests/fuzz/seeds/fuzz_dlib_model/tiny_model, a well-formed model of 2 parts and one
# tree (tools/data/tiny_dlib_model.py writes it; dlib's own deserialize takes it too) and
# its variant with a NaN leaf. UBSan with float-cast-overflow (not in `undefined`), every
# finding fatal: predict turns no NaN or out-of-range float into a pixel's integers.
fuzz-dlib: $(FACE_INC)
	mkdir -p $(B)/libfuzzer/corpus-fuzz_dlib_model $(B)/libfuzzer/seeds-fuzz_dlib_model
	clang++ -std=c++14 $(POSIX) -fsanitize=fuzzer,address,undefined,float-cast-overflow -fno-sanitize-recover=all \
	  -g -O1 -Itools/features -Itools/common \
	  -I$(dir $(FACE_INC)) $(DLIB_CFLAGS) tests/fuzz/fuzz_dlib_model.cc $(DLIB_LIBS) -o $(B)/libfuzzer/fuzz_dlib_model
	m=$${FSP_DLIB_MODEL:-/usr/share/dlib/shape_predictor_68_face_landmarks.dat}; \
	  head -c 300 "$$m" >$(B)/libfuzzer/seeds-fuzz_dlib_model/head300; \
	  head -c 65536 "$$m" >$(B)/libfuzzer/seeds-fuzz_dlib_model/head64k
	$(B)/libfuzzer/fuzz_dlib_model -max_total_time=$${FUZZ_SECONDS:-60} -max_len=70000 -rss_limit_mb=4096 \
	  $(B)/libfuzzer/corpus-fuzz_dlib_model $(B)/libfuzzer/seeds-fuzz_dlib_model tests/fuzz/seeds/fuzz_dlib_model

install: all
	mkdir -p $(DESTDIR)$(PREFIX)/lib $(DESTDIR)$(PREFIX)/include/facespline $(DESTDIR)$(PREFIX)/bin \
	  $(DESTDIR)$(MANPREFIX)/man1 $(DESTDIR)$(MANPREFIX)/man3 $(DESTDIR)$(MANPREFIX)/man5 \
	  $(DESTDIR)$(PREFIX)/share/facespline
	cp -f $(CORE_LIB) $(RENDER_LIB) $(DESTDIR)$(PREFIX)/lib/
	cp -f include/facespline.h $(DESTDIR)$(PREFIX)/include/
	cp -f include/facespline/*.h $(DESTDIR)$(PREFIX)/include/facespline/
	cp -f $(FACERENDER) $(DESTDIR)$(PREFIX)/bin/
	for m in $(MAN1); do cp -f $$m $(DESTDIR)$(MANPREFIX)/man1/; done
	for m in $(MAN3); do cp -f $$m $(DESTDIR)$(MANPREFIX)/man3/; done
	for m in $(MAN5); do cp -f $$m $(DESTDIR)$(MANPREFIX)/man5/; done
	for f in data/share/*; do [ -e "$$f" ] && cp -f $$f $(DESTDIR)$(PREFIX)/share/facespline/ || true; done
	mkdir -p $(DESTDIR)$(PREFIX)/lib/pkgconfig
	printf 'prefix=%s\nlibdir=$${prefix}/lib\nincludedir=$${prefix}/include\n\nName: facespline\nDescription: B-spline face masks fitted to range scans\nVersion: %s\nCflags: -I$${includedir}\nLibs: -L$${libdir} -lfacespline -lm\n' \
	  '$(PREFIX)' '$(VERSION)' > $(DESTDIR)$(PREFIX)/lib/pkgconfig/facespline.pc

uninstall:
	rm -f $(DESTDIR)$(PREFIX)/lib/libfacespline.a $(DESTDIR)$(PREFIX)/lib/libfacespline-render.a
	rm -rf $(DESTDIR)$(PREFIX)/include/facespline $(DESTDIR)$(PREFIX)/include/facespline.h
	rm -f $(DESTDIR)$(PREFIX)/bin/facerender
	rm -rf $(DESTDIR)$(PREFIX)/share/facespline
	rm -f $(DESTDIR)$(PREFIX)/lib/pkgconfig/facespline.pc

options:
	@echo "facespline $(VERSION) build options:"
	@echo "CC        = $(CC)"
	@echo "CFLAGS    = $(CFLAGS) $(WERROR) $(EXTRA)"
	@echo "CPPFLAGS  = $(CPPFLAGS)"
	@echo "LDFLAGS   = $(LDFLAGS)"
	@echo "PREFIX    = $(PREFIX)"
	@echo "SANFLAGS  = $(SANFLAGS)"
	@echo "libs      = $(OSMESA_LIBS) $(EXR_LIBS) $(PNG_LIBS) (renderer, tools); $(QHULL_LIBS) $(CMOCKA_LIBS) (tests, benchmarks)"
	@echo "dlib      = $(if $(DLIB_CFLAGS),$(DLIB_LIBS) (the 68-point landmark detector),not found or DLIB=no: the geometric landmark detector alone)"
	@echo "embree    = $(if $(EMBREE_LIBS),$(EMBREE_LIBS) (clipbench rows embree, embree_robust),not found: clipbench without its rows)"

clean:
	rm -rf $(B) demo

FORCE:
.PHONY: all core check-cross $(CROSS:%=check-cross-%) coverage memcheck mutate tests run-progs check check-build $(CHECK_PARTS) bench demo fuzz fuzz-dlib install uninstall options clean FORCE
.SECONDARY:

# Only this build's dependency files: a nested build ($(B)/san) may be compiling meanwhile.
-include $(shell find $(B)/obj -name '*.d' 2>/dev/null)
