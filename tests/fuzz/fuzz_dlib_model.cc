// tests/fuzz/fuzz_dlib_model.cc — the wrapper's own reader of dlib's shape-model file
// (read_model in tools/features/dlib_detect.cc, included here for its internal linkage) on
// arbitrary bytes: it takes them or declines, never reads or writes out of bounds, never
// hangs; a model it takes is consistent (every tree's splits index its cascade's feature
// pixels, the trees and their leaves line up), which is what predict's walk relies on.
// C++ and dlib: `make fuzz-dlib` builds it with clang's libFuzzer, seeded with the head of the
// installed model (not shipped: its training data is licensed for non-commercial research).
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "dlib_detect.cc"

extern "C" void tool_time_mark(const char *) {}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0)
        return 0;
    std::FILE *f = fmemopen(const_cast<uint8_t *>(data), size, "rb");
    if (!f)
        return 0;
    shape_model m;
    bool ok = read_model(m, f, size);
    std::fclose(f);
    if (!ok)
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
    return 0;
}
