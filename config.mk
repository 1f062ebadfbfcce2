# facespline build configuration: the knobs. The rules are in Makefile.
VERSION = 0.1.0

PREFIX = /usr/local
MANPREFIX = $(PREFIX)/share/man
DESTDIR =

CC = cc
AR = ar
PKG_CONFIG = pkg-config

# Warnings of STYLE.md; `make check` adds -Werror.
WARN = -std=c99 -Wall -Wextra -Wpedantic -Wshadow -Wconversion \
       -Wstrict-prototypes -Wmissing-prototypes
# G: the debug information (make check builds with G=-g1, line tables only: the reports
# keep their files and lines, and the build takes less CPU).
G = -g
OPT = -O2 $(G)
CFLAGS = $(OPT) $(WARN)
CPPFLAGS = -Iinclude
LDFLAGS =

# ASan + UBSan flags used by the second pass of `make check`.
SANFLAGS = -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all

# Libraries of the tools, the renderer and the tests (never the core).
PNG_CFLAGS = $$($(PKG_CONFIG) --cflags libpng)
PNG_LIBS = $$($(PKG_CONFIG) --libs libpng)
OSMESA_CFLAGS = $$($(PKG_CONFIG) --cflags osmesa)
# The renderer loads OSMesa at its first drawing (src/render/gl_load.c: dlopen of
# OSMESA_SONAME, or of $FSP_OSMESA_LIBRARY), not at each start: libOSMesa brings libLLVM,
# whose loading costs a run 0.06 s of CPU (2 s under valgrind). So what links the renderer
# links LOAD_LIBS, not OSMESA_LIBS; only code that calls OSMesa itself (test_render,
# renderbench's bare loop) links that.
OSMESA_SONAME = libOSMesa.so.8
OSMESA_LIBS = $$($(PKG_CONFIG) --libs osmesa)
LOAD_LIBS = -ldl -lpthread
EXR_CFLAGS = $$($(PKG_CONFIG) --cflags OpenEXR)
EXR_LIBS = -lOpenEXRCore-3_1
CMOCKA_CFLAGS = $$($(PKG_CONFIG) --cflags cmocka)
CMOCKA_LIBS = $$($(PKG_CONFIG) --libs cmocka)
QHULL_LIBS = -lqhull_r
# Intel Embree 3, for clipbench's embree rows only (bench, like qhull): found by compiling
# its header (Debian's libembree-dev has no pkg-config file). Empty: clipbench is built
# without those rows and says so.
EMBREE_CFLAGS := $(shell $(CC) -E -include embree3/rtcore.h -x c /dev/null >/dev/null 2>&1 && echo -DFSP_HAVE_EMBREE)
EMBREE_LIBS := $(if $(EMBREE_CFLAGS),-lembree3)
# dlib: the trained 68-point landmark detector of the tools (tools/features/dlib_detect.cc,
# C++), found by pkg-config. `make DLIB=no` (or no libdlib-dev) builds without it: the tools
# keep the geometric detector and say so. Its model comes with libdlib-data.
DLIB =
CXX = g++
CXXFLAGS = $(OPT) -Wall -Wextra
DLIB_CFLAGS := $(if $(filter no,$(DLIB)),,$(shell $(PKG_CONFIG) --exists dlib-1 2>/dev/null && echo -DFSP_HAVE_DLIB))
DLIB_PKG_CFLAGS := $(if $(DLIB_CFLAGS),$(shell $(PKG_CONFIG) --cflags dlib-1))
DLIB_LIBS := $(if $(DLIB_CFLAGS),$(shell $(PKG_CONFIG) --libs dlib-1) -lstdc++)
# zlib: the tools read .obj.gz, .ply.gz and .vtk.gz (libpng needs it anyway).
ZLIB_CFLAGS = $$($(PKG_CONFIG) --cflags zlib)
ZLIB_LIBS = $$($(PKG_CONFIG) --libs zlib)
# libjpeg-turbo's TurboJPEG API: the tools read JPEG textures (tools/features/image.c).
JPEG_CFLAGS = $$($(PKG_CONFIG) --cflags libturbojpeg)
JPEG_LIBS = $$($(PKG_CONFIG) --libs libturbojpeg)

# Debian packages `make demo` and `.ci/run` install when they are missing.
# (one line: .ci/run reads it with sed before make is known to be installed)
DEBS = build-essential pkg-config libcmocka-dev libpng-dev libosmesa6-dev libopenexr-dev libqhull-dev zlib1g-dev libturbojpeg0-dev groff-base libdlib-dev libdlib-data
# What only CI and the extra checks need, on top of DEBS (.ci/run installs these too):
# Embree (clipbench's embree rows), valgrind (make memcheck), lcov (make coverage), clang (make fuzz), the cross compilers and qemu-user (make check-cross runs the core's suites under it).
CI_DEBS = libembree-dev valgrind lcov clang gcc-aarch64-linux-gnu gcc-arm-linux-gnueabihf qemu-user

# Jobs `make check` runs its parts with (unless make was given -jN): the number of cores.
JOBS = $$(nproc 2>/dev/null || echo 2)

# Cross compilers of `make check-cross` (each TRIPLET-gcc, TRIPLET-ar, TRIPLET-nm).
CROSS = aarch64-linux-gnu arm-linux-gnueabihf
