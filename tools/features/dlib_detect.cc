// tools/features/dlib_detect.cc — the C interface of dlib_detect.h over dlib's HOG frontal
// face detector and 68-point shape predictor. Nothing leaves this file as an exception.
#include "dlib_detect.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <mutex>
#include <new>
#include <sstream>
#include <string>

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>

extern "C" void tool_time_mark(const char *what); // tools/common/tool.h (C, never throws)

#include "face_detector.inc" // face_detector_bytes, face_detector_size: made by the build

namespace {

// The model, loaded once: the predictor is only read after loading, so threads share it.
// The face detector is read once too, from the bytes the build serialised it to
// (tools/data/gen_face_detector.cc; dlib's own get_frontal_face_detector decompresses a
// copy compiled into the library, a third of a second, and stands in should the bytes not
// read): each tool_dlib gets a copy, as a detector object is not shared between threads.
struct model_store {
    std::mutex lock;
    std::string path;
    dlib::shape_predictor *sp = nullptr;
    dlib::frontal_face_detector *detector = nullptr;
    double seconds = 0;
};

// Reads the store's detector unless it is there; a failure leaves it NULL and says why.
void decode_detector(model_store &s, std::string &why)
{
    try {
        if (!s.detector) {
            dlib::frontal_face_detector *d = new dlib::frontal_face_detector;
            try {
                std::istringstream in(std::string(reinterpret_cast<const char *>(face_detector_bytes),
                                                  face_detector_size));
                dlib::deserialize(*d, in);
            } catch (...) {
                try {
                    *d = dlib::get_frontal_face_detector();
                } catch (...) {
                    delete d;
                    throw;
                }
            }
            s.detector = d;
            tool_time_mark("model: face detector read");
        }
    } catch (const std::exception &e) {
        why = e.what();
    } catch (...) {
        why = "an unknown error";
    }
}

model_store &store()
{
    static model_store s;
    return s;
}

void set_err(char *err, size_t n, const std::string &msg)
{
    if (err && n)
        std::snprintf(err, n, "%s", msg.c_str());
}

} // namespace

struct tool_dlib {
    dlib::frontal_face_detector detector;
    const dlib::shape_predictor *sp;
};

extern "C" const char *tool_dlib_model_path(void)
{
    const char *e = std::getenv("FSP_DLIB_MODEL");
    return e && *e ? e : TOOL_DLIB_MODEL_DEFAULT;
}

extern "C" double tool_dlib_load_seconds(void)
{
    try {
        std::lock_guard<std::mutex> g(store().lock);
        return store().seconds;
    } catch (...) {
        return 0;
    }
}

extern "C" tool_dlib *tool_dlib_open(const char *model, char *err, size_t errlen)
{
    tool_dlib *d = nullptr;
    try {
        model_store &s = store();
        std::string path = model ? model : tool_dlib_model_path();
        {
            std::lock_guard<std::mutex> g(s.lock);
            std::string why;
            if (!s.sp || s.path != path) {
                auto t0 = std::chrono::steady_clock::now();
                std::ifstream probe(path, std::ios::binary);
                if (!probe) {
                    set_err(err, errlen, path + ": the 68-point shape model cannot be opened (Debian's "
                                                "libdlib-data installs it; FSP_DLIB_MODEL names another)");
                    return nullptr;
                }
                probe.close();
                dlib::shape_predictor *sp = nullptr;
                std::string bad;
                try {
                    sp = new dlib::shape_predictor;
                    tool_time_mark("model: reading the file");
                    dlib::deserialize(path) >> *sp;
                    tool_time_mark("model: shape model read");
                } catch (const std::exception &e) {
                    bad = e.what();
                } catch (...) {
                    bad = "an unknown error";
                }
                if (!bad.empty()) {
                    delete sp;
                    set_err(err, errlen, path + ": not a dlib shape predictor model (" + bad + ")");
                    return nullptr;
                }
                if (sp->num_parts() != 68) {
                    std::string n = std::to_string(sp->num_parts());
                    delete sp;
                    set_err(err, errlen, path + ": a shape model of " + n + " points, not 68");
                    return nullptr;
                }
                delete s.sp; // a model for another path (only when a caller switches paths)
                s.sp = sp;
                s.path = path;
                s.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            }
            decode_detector(s, why);
            if (!s.detector) {
                set_err(err, errlen, "dlib: the face detector: " + why);
                return nullptr;
            }
            d = new tool_dlib;
            d->sp = s.sp;
            d->detector = *s.detector;
        }
        return d;
    } catch (const std::exception &e) {
        delete d;
        set_err(err, errlen, std::string("dlib: ") + e.what());
    } catch (...) {
        delete d;
        set_err(err, errlen, "dlib: an unknown error");
    }
    return nullptr;
}

extern "C" void tool_dlib_close(tool_dlib *d)
{
    try {
        delete d;
    } catch (...) {
    }
}

namespace {

// The iBUG 300-W markup's left-right pairs: the point a mirror image of the face puts at
// each index (the jaw 0-16 runs from the subject's right ear to the left; brows 17-21 right,
// 22-26 left; nose bridge 27-30 and 33, chin 8, the lips' middle 51, 57, 62, 66 on the
// midline; eyes 36-41 right, 42-47 left, each from its outer corner over the lid; mouth
// corners 48 / 54, inner 60 / 64).
const int ibug_pairs[][2] = { { 0, 16 },  { 1, 15 },  { 2, 14 },  { 3, 13 },  { 4, 12 },  { 5, 11 },
                              { 6, 10 },  { 7, 9 },   { 17, 26 }, { 18, 25 }, { 19, 24 }, { 20, 23 },
                              { 21, 22 }, { 31, 35 }, { 32, 34 }, { 36, 45 }, { 37, 44 }, { 38, 43 },
                              { 39, 42 }, { 40, 47 }, { 41, 46 }, { 48, 54 }, { 49, 53 }, { 50, 52 },
                              { 55, 59 }, { 56, 58 }, { 60, 64 }, { 61, 63 }, { 65, 67 } };

int find(tool_dlib *d, const unsigned char *grey, int w, int h, int mirror, tool_dlib_face *face, char *err,
         size_t errlen)
{
    try {
        if (!d || !grey || w < 1 || h < 1) {
            set_err(err, errlen, "dlib: no detector or an empty image");
            return -1;
        }
        dlib::array2d<unsigned char> img(h, w);
        for (int y = 0; y < h; y++) {
            const unsigned char *row = grey + (size_t)y * (size_t)w;
            if (mirror)
                for (int x = 0; x < w; x++)
                    img[y][x] = row[w - 1 - x];
            else
                std::memcpy(&img[y][0], row, (size_t)w);
        }
        std::vector<dlib::rect_detection> dets;
        d->detector(img, dets, 0.0);
        if (dets.empty())
            return 0;
        size_t best = 0;
        for (size_t i = 1; i < dets.size(); i++)
            if (dets[i].detection_confidence > dets[best].detection_confidence)
                best = i;
        const dlib::rectangle &b = dets[best].rect;
        dlib::full_object_detection shape = (*d->sp)(img, b);
        int to[68];
        for (int k = 0; k < 68; k++)
            to[k] = k;
        if (mirror)
            for (const auto &p : ibug_pairs) {
                to[p[0]] = p[1];
                to[p[1]] = p[0];
            }
        // pixel x of the mirror is w - 1 - x here (pixel centres at x + 0.5 about w / 2)
        face->box[0] = mirror ? (double)(w - 1 - b.right()) : (double)b.left();
        face->box[1] = (double)b.top();
        face->box[2] = mirror ? (double)(w - 1 - b.left()) : (double)b.right();
        face->box[3] = (double)b.bottom();
        face->score = dets[best].detection_confidence;
        for (unsigned long k = 0; k < 68; k++) {
            double x = (double)shape.part(k).x();
            face->pts[to[k]][0] = mirror ? (double)(w - 1) - x : x;
            face->pts[to[k]][1] = (double)shape.part(k).y();
        }
        return 1;
    } catch (const std::exception &e) {
        set_err(err, errlen, std::string("dlib: ") + e.what());
    } catch (...) {
        set_err(err, errlen, "dlib: an unknown error");
    }
    return -1;
}

} // namespace

extern "C" int tool_dlib_find(tool_dlib *d, const unsigned char *grey, int w, int h, tool_dlib_face *face,
                              char *err, size_t errlen)
{
    return find(d, grey, w, h, 0, face, err, errlen);
}

extern "C" int tool_dlib_find_mirrored(tool_dlib *d, const unsigned char *grey, int w, int h,
                                       tool_dlib_face *face, char *err, size_t errlen)
{
    return find(d, grey, w, h, 1, face, err, errlen);
}
