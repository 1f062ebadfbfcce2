// tests/fuzz/fuzz_dlib_model.cc — the wrapper's own reader of dlib's shape-model file
// (read_model in tools/features/dlib_detect.cc, included here for its internal linkage) and
// its cascade (predict) on arbitrary bytes: the reader takes them or declines, never reads
// or writes out of bounds, never hangs; a model it takes is consistent (every tree's splits
// index its cascade's feature pixels, the trees and their leaves line up) and its every
// value within the limits the reader states. predict runs on what it takes, and on what a
// reader without the value limits would take (NaN, Inf, 1e38 anywhere), over a fixed grey
// gradient and face box: it gives points inside the picture's range or declines, and no
// float becomes an integer out of range (`make fuzz-dlib` adds float-cast-overflow to
// UBSan for that). C++ and dlib: `make fuzz-dlib` builds it with clang's libFuzzer, seeded
// with the head of the installed model (not shipped: its training data is licensed for
// non-commercial research) and tests/fuzz/seeds/fuzz_dlib_model.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "dlib_detect.cc"

extern "C" void tool_time_mark(const char *) {}

namespace {

// The picture predict runs on: 48 x 40 pixels, grey rising to the right and down, and a
// face box inside it.
const dlib::array2d<unsigned char> &gradient()
{
    static dlib::array2d<unsigned char> img;
    if (img.size() == 0) {
        img.set_size(40, 48);
        for (long y = 0; y < img.nr(); y++)
            for (long x = 0; x < img.nc(); x++)
                img[y][x] = (unsigned char)(4 * x + 2 * y);
    }
    return img;
}

// predict on the gradient: declines (why said) or gives every point in the picture's range.
void predict_on_gradient(const shape_model &m)
{
    const dlib::array2d<unsigned char> &img = gradient();
    const dlib::rectangle box(10, 8, 37, 35);
    dlib::full_object_detection out;
    std::string why;
    if (!m.predict(img, box, out, why)) {
        if (why.empty())
            std::abort();
        return;
    }
    if (out.num_parts() != (unsigned long)m.initial_shape.size() / 2)
        std::abort();
    for (unsigned long k = 0; k < out.num_parts(); k++)
        if (out.part(k).x() < -img.nc() || out.part(k).x() > 2 * img.nc() || out.part(k).y() < -img.nr() ||
            out.part(k).y() > 2 * img.nr())
            std::abort();
}

bool within(float x, float lim)
{
    return std::isfinite(x) && std::fabs(x) <= lim;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0)
        return 0;
    for (int check = 1; check >= 0; check--) {
        std::FILE *f = fmemopen(const_cast<uint8_t *>(data), size, "rb");
        if (!f)
            return 0;
        shape_model m;
        std::string why;
        read_result r = read_model(m, f, size, why, true, check != 0);
        std::fclose(f);
        if (r == READ_REFUSED && (!check || why.empty()))
            std::abort();
        if (r == READ_REFUSED) // again without the limits: what predict would meet
            continue;
        if (r == READ_DECLINED)
            return 0;
        const long n = m.initial_shape.size();
        if (n < 2 || n % 2 != 0 || m.split_at.size() != m.leaf_at.size() + 1)
            std::abort();
        for (size_t c = 0; c < m.cascades.size(); c++)
            for (size_t t = m.cascades[c].first_tree; t < m.cascades[c].first_tree + m.cascades[c].ntrees; t++)
                for (size_t s = m.split_at[t]; s < m.split_at[t + 1]; s++)
                    if (m.splits[s].idx1 >= m.cascades[c].anchor_idx.size() ||
                        m.splits[s].idx2 >= m.cascades[c].anchor_idx.size())
                        std::abort();
        if (check) { // every value within the reader's limits
            for (long k = 0; k < n; k++)
                if (!within(m.initial_shape(k), GEOMETRY_MAX))
                    std::abort();
            for (size_t s = 0; s < m.split_at.back(); s++)
                if (!within(m.splits[s].thresh, THRESH_MAX))
                    std::abort();
            for (size_t t = 0; t < m.leaf_at.size(); t++) {
                const size_t leaves = m.split_at[t + 1] - m.split_at[t] + 1;
                for (size_t k = 0; k < leaves * (size_t)n; k++)
                    if (!within(m.leaves[m.leaf_at[t] + k], GEOMETRY_MAX))
                        std::abort();
            }
            for (const cascade &c : m.cascades)
                for (const auto &d : c.deltas)
                    if (!within(d.x(), GEOMETRY_MAX) || !within(d.y(), GEOMETRY_MAX))
                        std::abort();
        }
        predict_on_gradient(m);
        return 0;
    }
    return 0;
}
