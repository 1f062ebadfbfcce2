/* include/facespline.h — all of libfacespline. See facespline(3). */
#ifndef FACESPLINE_H
#define FACESPLINE_H

#include "facespline/config.h"
#include "facespline/diag.h"
#include "facespline/bspline.h"
#include "facespline/solve.h"
#include "facespline/scan.h"
#include "facespline/landmark.h"
#include "facespline/mask.h"
#include "facespline/refine.h"
#include "facespline/tess.h"
#include "facespline/param.h"
#include "facespline/register.h"
#include "facespline/fit.h"
#include "facespline/synth.h"
#include "facespline/mesh.h"
#include "facespline/scanner.h"
#include "facespline/facs.h"
#include "facespline/anim.h"
#include "facespline/clip.h"

#endif
