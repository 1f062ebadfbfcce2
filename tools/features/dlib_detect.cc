// tools/features/dlib_detect.cc — the C interface of dlib_detect.h over dlib's HOG frontal
// face detector and 68-point shape predictor. Nothing leaves this file as an exception.
#include "dlib_detect.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <new>
#include <sstream>
#include <string>
#include <vector>

#include <sys/mman.h>

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>

extern "C" void tool_time_mark(const char *what); // tools/common/tool.h (C, never throws)

#include "face_detector.inc" // face_detector_bytes, face_detector_size: made by the build

namespace {

// The 68-point model as this file keeps it: dlib's shape_predictor's data (the mean shape,
// each cascade's feature pixels relative to it, the regression trees) in flat arrays, read
// straight from dlib's serialisation. dlib's own deserialize reads the 16 million floats of
// the leaves one virtual stream call and one small matrix allocation at a time (0.6 s of
// CPU, 70 MB of fresh pages in 120 000 allocations); here they go into one mapping that may
// take huge pages (about 0.1 s). predict() is shape_predictor::operator() over these
// arrays, dlib's own helpers doing the geometry, so its points are dlib's, to the bit
// (tool_dlib_check_reference compares them).
struct split {
    unsigned short idx1, idx2; // feature pixels of the tree's cascade
    float thresh;
};

struct cascade {
    std::vector<unsigned long> anchor_idx;
    std::vector<dlib::vector<float, 2>> deltas;
    size_t first_tree = 0, ntrees = 0;
};

// Memory of `bytes` mapped for one array that is written once and read after: anonymous,
// huge pages asked for (each fresh 4 KiB page costs a fault; a 2 MiB page one).
struct flat_block {
    flat_block() = default;
    flat_block(const flat_block &) = delete;
    flat_block &operator=(const flat_block &) = delete;
    void *base = nullptr;
    size_t len = 0;
    char *data = nullptr;
    bool make(size_t bytes)
    {
        const size_t huge = (size_t)2 << 20;
        len = bytes + huge;
        base = mmap(nullptr, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (base == MAP_FAILED) {
            base = nullptr;
            return false;
        }
        data = reinterpret_cast<char *>(((reinterpret_cast<size_t>(base) + huge - 1) / huge) * huge);
#ifdef MADV_HUGEPAGE
        (void)madvise(data, bytes, MADV_HUGEPAGE);
#endif
        return true;
    }
    ~flat_block()
    {
        if (base)
            munmap(base, len);
    }
};

// x as %g prints it, for messages.
std::string num(double x)
{
    char b[64];
    std::snprintf(b, sizeof b, "%g", x);
    return b;
}

struct shape_model {
    dlib::matrix<float, 0, 1> initial_shape;
    std::vector<cascade> cascades;
    // tree t: splits [split_at[t], split_at[t + 1]), leaves (each initial_shape.size()
    // floats) from leaf_at[t]
    std::vector<size_t> split_at, leaf_at;
    flat_block split_mem, leaf_mem;
    split *splits = nullptr;
    float *leaves = nullptr;

    unsigned long num_parts() const { return (unsigned long)initial_shape.size() / 2; }

    // dlib's shape_predictor::operator() (its feature pixels by
    // impl::extract_feature_pixel_values' own steps) on img in the box rect: true with the
    // points in out. Whatever the model's floats, no float becomes an integer out of range
    // and no point leaves that is not finite: false, with why, where the shape runs away
    // from the box (beyond SHAPE_MAX box sides, or scaled from the mean shape beyond
    // SCALE_MAX), a feature pixel lies beyond FEATURE_MAX box sides from the box, or a
    // final point beyond the picture's own size from its edges (the picture shows the face
    // its points belong to). A real model on a face, or on any box of a picture, stays
    // within a few box sides and a scale near 1.
    template <typename image_type>
    bool predict(const image_type &img, const dlib::rectangle &rect, dlib::full_object_detection &out,
                 std::string &why) const
    {
        const double SHAPE_MAX = 100, SCALE_MAX = 1000, FEATURE_MAX = 100, PIXEL_MAX = 1 << 30;
        dlib::matrix<float, 0, 1> current_shape = initial_shape;
        const long n = current_shape.size();
        std::vector<float> feature_pixel_values;
        const dlib::point_transform_affine tform_to_img = dlib::impl::unnormalizing_tform(rect);
        const dlib::rectangle area = dlib::get_rect(img);
        const double side = (double)std::max(std::max(rect.width(), rect.height()), 1ul);
        for (size_t ci = 0; ci <= cascades.size(); ci++) {
            for (long k = 0; k < n; k++)
                if (!(std::fabs(current_shape(k)) <= SHAPE_MAX)) {
                    why = "the shape ran away from the face box " +
                          (ci ? "after cascade " + std::to_string(ci) : std::string("at the start")) + " (point " +
                          std::to_string(k / 2 + 1) + ": " + num(current_shape(k)) +
                          " box sides; a shape stays within 100)";
                    return false;
                }
            if (ci == cascades.size())
                break;
            const cascade &c = cascades[ci];
            // extract_feature_pixel_values, with the scale and the pixels checked before
            // their casts (to float, to a pixel's integers)
            const dlib::matrix<double, 2, 2> tm =
                dlib::impl::find_tform_between_shapes(initial_shape, current_shape).get_m();
            for (long k = 0; k < 4; k++)
                if (!(std::fabs(tm(k / 2, k % 2)) <= SCALE_MAX)) {
                    why = "the shape's scale against the mean shape before cascade " + std::to_string(ci + 1) +
                          " is " + num(tm(k / 2, k % 2)) + " (a shape's stays within 1000)";
                    return false;
                }
            const dlib::matrix<float, 2, 2> tform = dlib::matrix_cast<float>(tm);
            dlib::const_image_view<image_type> view(img);
            feature_pixel_values.resize(c.deltas.size());
            for (unsigned long i = 0; i < feature_pixel_values.size(); ++i) {
                const dlib::vector<double, 2> q =
                    tform_to_img(tform * c.deltas[i] + dlib::impl::location(current_shape, c.anchor_idx[i]));
                if (!(q.x() >= rect.left() - FEATURE_MAX * side && q.x() <= rect.right() + FEATURE_MAX * side &&
                      q.y() >= rect.top() - FEATURE_MAX * side && q.y() <= rect.bottom() + FEATURE_MAX * side &&
                      std::fabs(q.x()) <= PIXEL_MAX && std::fabs(q.y()) <= PIXEL_MAX)) {
                    why = "cascade " + std::to_string(ci + 1) + "'s feature pixel " + std::to_string(i + 1) +
                          " lies at (" + num(q.x()) + ", " + num(q.y()) + "), beyond 100 box sides from the face box";
                    return false;
                }
                const dlib::point p(q);
                if (area.contains(p))
                    feature_pixel_values[i] = dlib::get_pixel_intensity(view[p.y()][p.x()]);
                else
                    feature_pixel_values[i] = 0;
            }
            for (size_t t = c.first_tree; t < c.first_tree + c.ntrees; t++) {
                const split *sp = splits + split_at[t];
                const size_t ns = split_at[t + 1] - split_at[t];
                size_t i = 0;
                while (i < ns) {
                    if ((float)feature_pixel_values[sp[i].idx1] - (float)feature_pixel_values[sp[i].idx2] >
                        sp[i].thresh)
                        i = 2 * i + 1;
                    else
                        i = 2 * i + 2;
                }
                const float *leaf = leaves + leaf_at[t] + (i - ns) * (size_t)n;
                for (long k = 0; k < n; k++)
                    current_shape(k) += leaf[k];
            }
        }
        const double w = (double)area.width(), h = (double)area.height();
        std::vector<dlib::point> parts(current_shape.size() / 2);
        for (unsigned long i = 0; i < parts.size(); ++i) {
            const dlib::vector<double, 2> q = tform_to_img(dlib::impl::location(current_shape, i));
            if (!(q.x() >= -w && q.x() <= 2 * w && q.y() >= -h && q.y() <= 2 * h && std::fabs(q.x()) <= PIXEL_MAX &&
                  std::fabs(q.y()) <= PIXEL_MAX)) {
                why = "point " + std::to_string(i + 1) + " lies at (" + num(q.x()) + ", " + num(q.y()) +
                      "), beyond the picture's own size from its edges";
                return false;
            }
            parts[i] = q;
        }
        out = dlib::full_object_detection(rect, parts);
        return true;
    }
};

// dlib's serialisation (dlib/serialize.h) read from a file through one buffer. Every
// read fails (false) on anything but the binary format dlib writes today; the caller then
// leaves the file to dlib's own reader, which knows the older ones and words the errors.
class model_reader {
  public:
    explicit model_reader(std::FILE *f) : f_(f), buf_(1 << 20) {}

    // dlib's pack_int, unsigned: a byte holding the length (bits 0x70 reserved), then the
    // value's bytes, least significant first.
    bool get_unsigned(unsigned long &v)
    {
        if (!need(9))
            return false;
        unsigned size = buf_[pos_] & 0x8F;
        if (size > 8 || size == 0 || len_ - pos_ < size + 1)
            return false;
        v = 0;
        for (unsigned i = size; i >= 1; i--)
            v = (v << 8) | buf_[pos_ + i];
        pos_ += size + 1;
        return true;
    }
    // pack_int, signed: the length byte's 0x80 is the sign; `max_bytes` = sizeof the type.
    bool get_signed(long long &v, unsigned max_bytes)
    {
        if (!need(9))
            return false;
        unsigned char ch = buf_[pos_];
        unsigned size = ch & 0x0F;
        if (size > max_bytes || size == 0 || len_ - pos_ < size + 1)
            return false;
        unsigned long long u = 0;
        for (unsigned i = size; i >= 1; i--)
            u = (u << 8) | buf_[pos_ + i];
        if (u >> (8 * max_bytes - 1)) // beyond the type's positive range: not written by dlib
            return false;
        pos_ += size + 1;
        v = (ch & 0x80) ? -(long long)u : (long long)u;
        return true;
    }
    // A float: dlib's float_details, a signed 64-bit mantissa and a signed 16-bit exponent,
    // converted as float_details::convert_to_T<float> does.
    bool get_float(float &x)
    {
        long long m, e;
        if (!need(1) || (buf_[pos_] & 0x70) != 0) // dlib's older text format
            return false;
        if (!get_signed(m, 8) || !get_signed(e, 2))
            return false;
        if (e >= -126 && e <= 127) {
            // std::ldexp's value: the product by a power of two in range is rounded once,
            // as ldexp rounds (the mantissa's conversion is the same)
            float p;
            const unsigned bits = (unsigned)(e + 127) << 23;
            std::memcpy(&p, &bits, sizeof p);
            x = (float)m * p;
        } else if (e < 32000)
            x = std::ldexp((float)m, (int)e);
        else if (e == 32000)
            x = std::numeric_limits<float>::infinity();
        else if (e == 32001)
            x = -std::numeric_limits<float>::infinity();
        else
            x = std::numeric_limits<float>::quiet_NaN();
        return true;
    }
    // A dlib::matrix<float,0,1>'s size: rows and columns (negated in the newer format).
    bool get_matrix_size(long long &nr, long long &nc)
    {
        if (!get_signed(nr, 8) || !get_signed(nc, 8))
            return false;
        nr = nr < 0 ? -nr : nr;
        nc = nc < 0 ? -nc : nc;
        return true;
    }
    bool at_end() { return !need(1); }
    // Bytes of the file read so far: where the next value starts.
    size_t offset() const { return base_ + pos_; }

  private:
    // At least n bytes buffered, or all that is left of the file.
    bool need(size_t n)
    {
        if (len_ - pos_ >= n)
            return true;
        std::memmove(buf_.data(), buf_.data() + pos_, len_ - pos_);
        len_ -= pos_;
        base_ += pos_;
        pos_ = 0;
        while (len_ < buf_.size() && !eof_) {
            size_t got = std::fread(buf_.data() + len_, 1, buf_.size() - len_, f_);
            len_ += got;
            if (got == 0)
                eof_ = true;
        }
        return len_ - pos_ >= 1;
    }
    std::FILE *f_;
    std::vector<unsigned char> buf_;
    size_t pos_ = 0, len_ = 0, base_ = 0;
    bool eof_ = false;
};

// What a real model's values can be, from what each one means: dlib's shape_predictor
// works in the face box's own frame (0 to 1 across the box), where a landmark of the mean
// shape, a leaf (a step of every landmark) and a delta (a feature pixel's offset from its
// anchor landmark) lie within GEOMETRY_MAX box sides, and a split's threshold is a
// difference of two pixel intensities, within THRESH_MAX (16-bit pixels' range; an 8-bit
// picture's differences are within 255). Every value is finite. Far beyond any trained
// model (the installed one's largest: 1.07 in the mean shape, 0.061 in a leaf, 0.19 in a
// delta, 64 for a threshold), near enough that predict's sums stay far from a float's
// range.
const float GEOMETRY_MAX = 10, THRESH_MAX = 65536;

enum read_result { READ_DECLINED = 0, READ_OK = 1, READ_REFUSED = -1 };

// why for a value out of its range: what it is, where (`also`, and the byte when `at`
// counts the file's own bytes), the value, and the range.
std::string value_refusal(const std::string &what, const std::string &also, bool file_bytes, size_t at, float x,
                          const char *range)
{
    std::string where = also;
    if (file_bytes)
        where += (where.empty() ? "" : ", ") + std::string("at byte ") + std::to_string(at);
    return what + (where.empty() ? "" : " (" + where + ")") + " is " + num(x) + ": " + range;
}

const char *const MEAN_RANGE = "a landmark of the mean shape, in face-box sides (0 to 1 across the box), is finite "
                               "and within -10 .. 10";
const char *const THRESH_RANGE = "a split's threshold, a difference of two pixel intensities, is finite and within "
                                 "-65536 .. 65536";
const char *const LEAF_RANGE = "a leaf, a step of the landmarks in face-box sides, is finite and within -10 .. 10";
const char *const DELTA_RANGE = "a feature pixel's offset from its landmark, in face-box sides, is finite and within "
                                "-10 .. 10";

std::string nth(unsigned long i, unsigned long n)
{
    return std::to_string(i + 1) + " of " + std::to_string(n);
}

// Reads dlib's serialised shape_predictor (its version 1: the mean shape, the forests,
// the anchors, the deltas) from f, of `bytes` bytes, into m. READ_DECLINED on any other
// layout; READ_REFUSED, with why, on a value no model has (beyond the limits above: a
// file of dlib's own layout, which dlib's reader would take as it is). `file_bytes`: the
// reader's byte offsets are the file's (why gives them). `check_values` false takes any
// float (for the fuzz target, which gives predict what a reader without the limits would).
read_result read_model(shape_model &m, std::FILE *f, size_t bytes, std::string &why, bool file_bytes = true,
                       bool check_values = true)
{
    model_reader in(f);
    long long version, nr, nc;
    unsigned long ncasc, u;
    if (!in.get_signed(version, 4) || version != 1 || !in.get_matrix_size(nr, nc) || nc != 1 || nr < 2 ||
        nr % 2 != 0 || nr > 100000)
        return READ_DECLINED;
    m.initial_shape.set_size((long)nr);
    for (long k = 0; k < (long)nr; k++) {
        const size_t at = in.offset();
        if (!in.get_float(m.initial_shape(k)))
            return READ_DECLINED;
        if (check_values && !(std::fabs(m.initial_shape(k)) <= GEOMETRY_MAX)) {
            why = value_refusal("the mean shape's value " + nth((unsigned long)k, (unsigned long)nr),
                                "point " + std::to_string(k / 2 + 1) + "'s " + (k % 2 ? "y" : "x"), file_bytes, at, m.initial_shape(k), MEAN_RANGE);
            return READ_REFUSED;
        }
    }
    if (!in.get_unsigned(ncasc) || ncasc == 0 || ncasc > 1000)
        return READ_DECLINED;
    // Each serialised float takes 4 bytes or more, a split 8 or more: the file's size
    // bounds both arrays (their pages are only mapped where written).
    if (!m.split_mem.make(bytes / 8 * sizeof(split) + sizeof(split)) || !m.leaf_mem.make(bytes + sizeof(float)))
        return READ_DECLINED;
    m.splits = reinterpret_cast<split *>(m.split_mem.data);
    m.leaves = reinterpret_cast<float *>(m.leaf_mem.data);
    const size_t max_splits = bytes / 8 + 1, max_leaf_floats = bytes / 4 + 1;
    size_t nsplits = 0, nleaf_floats = 0;
    std::vector<unsigned long> max_idx(ncasc, 0);
    m.cascades.resize(ncasc);
    m.split_at.assign(1, 0);
    for (unsigned long c = 0; c < ncasc; c++) {
        unsigned long ntrees;
        if (!in.get_unsigned(ntrees) || ntrees > bytes)
            return READ_DECLINED;
        m.cascades[c].first_tree = m.leaf_at.size();
        m.cascades[c].ntrees = ntrees;
        for (unsigned long t = 0; t < ntrees; t++) {
            unsigned long ns, nl;
            if (!in.get_unsigned(ns) || ns > max_splits - nsplits)
                return READ_DECLINED;
            for (unsigned long i = 0; i < ns; i++) {
                unsigned long a, b;
                split &sp = m.splits[nsplits++];
                if (!in.get_unsigned(a) || !in.get_unsigned(b) || a > 65535 || b > 65535)
                    return READ_DECLINED;
                const size_t at = in.offset();
                if (!in.get_float(sp.thresh))
                    return READ_DECLINED;
                if (check_values && !(std::fabs(sp.thresh) <= THRESH_MAX)) {
                    why = value_refusal("cascade " + nth(c, ncasc) + ", tree " + nth(t, ntrees) + ", split " +
                                            nth(i, ns) + ": its threshold",
                                        "", file_bytes, at, sp.thresh, THRESH_RANGE);
                    return READ_REFUSED;
                }
                sp.idx1 = (unsigned short)a;
                sp.idx2 = (unsigned short)b;
                max_idx[c] = std::max(max_idx[c], std::max(a, b));
            }
            // a full tree: the walk in predict ends on a leaf for every split index
            if (!in.get_unsigned(nl) || nl != ns + 1 || (nl & (nl - 1)) != 0 ||
                nl * (size_t)nr > max_leaf_floats - nleaf_floats)
                return READ_DECLINED;
            m.split_at.push_back(nsplits);
            m.leaf_at.push_back(nleaf_floats);
            for (unsigned long l = 0; l < nl; l++) {
                long long lr, lc;
                if (!in.get_matrix_size(lr, lc) || lr != nr || lc != 1)
                    return READ_DECLINED;
                for (long long k = 0; k < nr; k++) {
                    const size_t at = in.offset();
                    float &x = m.leaves[nleaf_floats++];
                    if (!in.get_float(x))
                        return READ_DECLINED;
                    if (check_values && !(std::fabs(x) <= GEOMETRY_MAX)) {
                        why = value_refusal("cascade " + nth(c, ncasc) + ", tree " + nth(t, ntrees) + ", leaf " +
                                                nth(l, nl) + ", value " +
                                                nth((unsigned long)k, (unsigned long)nr),
                                            "", file_bytes, at, x, LEAF_RANGE);
                        return READ_REFUSED;
                    }
                }
            }
        }
    }
    if (!in.get_unsigned(u) || u != ncasc)
        return READ_DECLINED;
    for (unsigned long c = 0; c < ncasc; c++) {
        unsigned long n;
        if (!in.get_unsigned(n) || n > bytes)
            return READ_DECLINED;
        m.cascades[c].anchor_idx.resize(n);
        for (unsigned long i = 0; i < n; i++)
            if (!in.get_unsigned(m.cascades[c].anchor_idx[i]) || m.cascades[c].anchor_idx[i] >= (unsigned long)nr / 2)
                return READ_DECLINED;
    }
    if (!in.get_unsigned(u) || u != ncasc)
        return READ_DECLINED;
    for (unsigned long c = 0; c < ncasc; c++) {
        unsigned long n;
        if (!in.get_unsigned(n) || n != m.cascades[c].anchor_idx.size() || (n == 0 && m.cascades[c].ntrees) ||
            (n > 0 && max_idx[c] >= n))
            return READ_DECLINED;
        m.cascades[c].deltas.resize(n);
        for (unsigned long i = 0; i < n; i++)
            for (int xy = 0; xy < 2; xy++) {
                const size_t at = in.offset();
                float &x = m.cascades[c].deltas[i](xy);
                if (!in.get_float(x))
                    return READ_DECLINED;
                if (check_values && !(std::fabs(x) <= GEOMETRY_MAX)) {
                    why = value_refusal("cascade " + nth(c, ncasc) + ", feature pixel " + nth(i, n) + ": its delta " +
                                            (xy ? "y" : "x"),
                                        "", file_bytes, at, x, DELTA_RANGE);
                    return READ_REFUSED;
                }
            }
    }
    return in.at_end() ? READ_OK : READ_DECLINED;
}

// The model from path: read here, or, where this reader declines, by dlib's deserialize
// (older formats; its words for a broken file, in why) and then carried over through its
// own serialisation. nullptr with why; *refused when a value is out of its range.
shape_model *load_model(const std::string &path, std::string &why, bool &refused)
{
    refused = false;
    std::unique_ptr<shape_model> m(new shape_model);
    std::FILE *f = std::fopen(path.c_str(), "rb");
    if (!f) {
        why = "cannot be read";
        return nullptr;
    }
    long bytes = -1;
    if (std::fseek(f, 0, SEEK_END) == 0)
        bytes = std::ftell(f);
    read_result r = READ_DECLINED;
    if (bytes > 0 && std::fseek(f, 0, SEEK_SET) == 0)
        r = read_model(*m, f, (size_t)bytes, why);
    std::fclose(f);
    if (r == READ_OK)
        return m.release();
    if (r == READ_REFUSED) { // dlib's own layout: its reader would give the same values
        refused = true;
        return nullptr;
    }
    try {
        dlib::shape_predictor sp;
        dlib::deserialize(path) >> sp;
        std::string bytes_of;
        {
            std::ostringstream out(std::ios::binary);
            dlib::serialize(sp, out);
            bytes_of = out.str();
        }
        std::FILE *mf = fmemopen(&bytes_of[0], bytes_of.size(), "rb");
        if (!mf) {
            why = "cannot be read";
            return nullptr;
        }
        m.reset(new shape_model);
        r = read_model(*m, mf, bytes_of.size(), why, false);
        std::fclose(mf);
        if (r == READ_REFUSED) {
            why += " (as dlib's own reader reads the file)";
            refused = true;
            return nullptr;
        }
        if (r != READ_OK) {
            why = "its layout is not dlib's shape_predictor of version 1";
            return nullptr;
        }
        return m.release();
    } catch (const std::exception &e) {
        why = e.what();
    } catch (...) {
        why = "an unknown error";
    }
    return nullptr;
}

// The model, loaded once: the predictor is only read after loading, so threads share it.
// The face detector is read once too, from the bytes the build serialised it to
// (tools/data/gen_face_detector.cc; dlib's own get_frontal_face_detector decompresses a
// copy compiled into the library, a third of a second, and stands in should the bytes not
// read): each tool_dlib gets a copy, as a detector object is not shared between threads.
struct model_store {
    std::mutex lock;
    std::string path;
    std::shared_ptr<const shape_model> sp; // every handle holds it too: a path switch frees none in use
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
    std::shared_ptr<const shape_model> sp;
    std::string path; // sp's file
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
                std::string bad;
                bool refused;
                tool_time_mark("model: reading the file");
                shape_model *sp = load_model(path, bad, refused);
                tool_time_mark("model: shape model read");
                if (!sp) {
                    set_err(err, errlen,
                            path + (refused ? ": a dlib shape predictor model with a value no model has: " + bad
                                            : ": not a dlib shape predictor model (" + bad + ")"));
                    return nullptr;
                }
                if (sp->num_parts() != 68) {
                    std::string n = std::to_string(sp->num_parts());
                    delete sp;
                    set_err(err, errlen, path + ": a shape model of " + n + " points, not 68");
                    return nullptr;
                }
                s.sp.reset(sp); // handles of the path before keep their model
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
            d->path = s.path;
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
        dlib::full_object_detection shape;
        std::string why;
        if (!d->sp->predict(img, b, shape, why)) {
            set_err(err, errlen, d->path + ": the shape model's points for the face found are unusable: " + why);
            return -1;
        }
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

extern "C" int tool_dlib_check_reference(tool_dlib *d, const unsigned char *grey, int w, int h, int *boxes,
                                         int *differ, char *err, size_t errlen)
{
    try {
        if (!d || !grey || w < 1 || h < 1) {
            set_err(err, errlen, "dlib: no detector or an empty image");
            return -1;
        }
        dlib::shape_predictor ref;
        dlib::deserialize(d->path) >> ref;
        dlib::array2d<unsigned char> img(h, w);
        for (int y = 0; y < h; y++)
            std::memcpy(&img[y][0], grey + (size_t)y * (size_t)w, (size_t)w);
        std::vector<dlib::rectangle> rects;
        std::vector<dlib::rect_detection> dets;
        d->detector(img, dets, 0.0);
        for (const auto &det : dets)
            rects.push_back(det.rect);
        // boxes about the picture's middle, moved and scaled, face or not: every branch of
        // the trees and pixels outside the picture are met
        for (int k = 0; k < 9; k++) {
            long side = (long)(std::min(w, h) * (0.3 + 0.1 * k)), cx = w / 2 + (k - 4) * w / 16, cy = h / 2 - (k % 3 - 1) * h / 10;
            rects.push_back(dlib::rectangle(cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2));
        }
        *boxes = (int)rects.size();
        *differ = 0;
        for (const auto &r : rects) {
            dlib::full_object_detection a, b = ref(img, r);
            std::string why;
            if (!d->sp->predict(img, r, a, why)) {
                set_err(err, errlen, d->path + ": the shape model's points are unusable: " + why);
                return -1;
            }
            for (unsigned long k = 0; k < a.num_parts(); k++)
                *differ += a.part(k) != b.part(k);
        }
        return 0;
    } catch (const std::exception &e) {
        set_err(err, errlen, std::string("dlib: ") + e.what());
    } catch (...) {
        set_err(err, errlen, "dlib: an unknown error");
    }
    return -1;
}
