/* tools/features/dlib_detect.h — dlib's HOG frontal face detector and its 68-point shape
 * predictor (iBUG 300-W markup) behind a C interface. The implementation
 * (dlib_detect.cc, C++) catches every exception; it is built only when config.mk finds
 * dlib (FSP_HAVE_DLIB). The shape model is loaded once per process and shared (it is
 * read-only); each tool_dlib holds its own face detector, which dlib does not let threads
 * share: one tool_dlib per thread. */
#ifndef FSP_TOOL_DLIB_DETECT_H
#define FSP_TOOL_DLIB_DETECT_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Where Debian's libdlib-data puts the model; $FSP_DLIB_MODEL overrides it. */
#define TOOL_DLIB_MODEL_DEFAULT "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"

typedef struct tool_dlib tool_dlib;

/* One face: the detector's box (left, top, right, bottom in pixels), its score (dlib's
 * detection confidence: above 0 is a detection, about 0.5 and more a clear one) and the
 * 68 points (x, y in pixels, the image's top-left corner at 0, 0). */
typedef struct tool_dlib_face {
    double box[4];
    double score;
    double pts[68][2];
} tool_dlib_face;

/* The model path in use: $FSP_DLIB_MODEL when set and not empty, else the default. */
const char *tool_dlib_model_path(void);

/* A detector with the shape model of `model` (NULL: tool_dlib_model_path()), loading the
 * model the first time a path is asked for (later calls with the same path share it; a
 * model stays while a detector opened with it is open). NULL with
 * a message in err[0..errlen) naming the file when it is missing, not a shape model, or
 * one with a value no model has (a NaN, an infinity, a landmark, leaf or feature-pixel
 * offset beyond 10 face-box sides, a threshold beyond 65536: what and where is said). */
tool_dlib *tool_dlib_open(const char *model, char *err, size_t errlen);
void tool_dlib_close(tool_dlib *d);

/* Seconds the process spent loading the model (0 before it is loaded). */
double tool_dlib_load_seconds(void);

/* Finds the face of the highest score in the grey image grey[0..w*h) (row 0 at the top)
 * and its 68 points. Returns 1 with *face filled, 0 when no face was found, -1 with a
 * message in err on an error (dlib threw) or when the model's shape for the face found
 * is unusable (it runs away from the face box, or a point lies beyond the picture's own
 * size from its edges: the model file and the reason are named, *face is not written). */
int tool_dlib_find(tool_dlib *d, const unsigned char *grey, int w, int h, tool_dlib_face *face,
                   char *err, size_t errlen);

/* tool_dlib_find on the left-right mirror image of grey (test-time augmentation: dlib's
 * own left-right biases change sign in the mirror), with the face given back in grey's
 * own pixels and labels: x is w - 1 - x of the mirror's, and each point takes the index of
 * its iBUG mirror partner (36, the subject's right eye's outer corner in the mirror, is
 * 45 in grey), the box the mirror's box mirrored. The same returns as tool_dlib_find. */
int tool_dlib_find_mirrored(tool_dlib *d, const unsigned char *grey, int w, int h, tool_dlib_face *face,
                            char *err, size_t errlen);

/* For the tests: the 68 points of this file's reader and predictor against dlib's own
 * (shape_predictor deserialised by dlib from the model file the handle was opened with, a
 * slow load), in grey for every face the detector finds and nine boxes about the middle,
 * moved and scaled.
 * 0 with *boxes compared and *differ points that are not the same pixel, or -1 with a
 * message in err. */
int tool_dlib_check_reference(tool_dlib *d, const unsigned char *grey, int w, int h, int *boxes, int *differ,
                              char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
