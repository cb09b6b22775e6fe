// ri.hpp with exceptions disabled (-fno-exceptions): only the std::error_code
// overloads exist, and they report every failure. Prints "cpp-noexcept: N passed, M failed".
#include "ri.hpp"

#include <cstdio>
#include <utility>

static unsigned passed, failed;
#define CHECK(c) ((c) ? ++passed : (++failed, std::fprintf(stderr, "FAIL %d: %s\n", __LINE__, #c)))

int main()
{
    static_assert(RI_HPP_EXCEPTIONS == 0, "built with -fno-exceptions");
    std::error_code ec;
    ri::Config bad = ri::default_config();
    bad.clearance_m = 0.0f;
    ri::Grid none(4, 3, bad, {0.0f, 0.0f}, ec);
    CHECK(ec == ri::status::clearance && !none);
    ri::Grid g(4, 3, ri::default_config(), {0.0f, -0.3f}, ec);
    CHECK(!ec && g);
    float xyz[3 * 40];
    for (int i = 0; i < 40; ++i) {
        xyz[3 * i] = 0.25f;
        xyz[3 * i + 1] = 0.0f;
        xyz[3 * i + 2] = (i % 2) ? 0.01f : -0.01f;
    }
    ri::IngestStats st = g.ingest_interleaved(ri::span<const float>(xyz, 120), ec);
    CHECK(!ec && st.accepted == 40);
    g.ingest(xyz, xyz + 1, xyz + 2, 40, 3, ec);
    CHECK(ec == ri::status::stride_too_small);
    ri::Cell c = g.cell(1, 1, ec);
    CHECK(!ec && c.valid() && c.count == 40);
    g.cell(9, 9, ec);
    CHECK(ec == ri::status::outside_grid);
    float h = g.step_height_m(1, 1, 0.95f, ec);
    CHECK(!ec && h > 0.03f && h < 0.05f);
    CHECK(g.summary().valid == 1);
    // The empty state (default-constructed or moved-from) reports, never crashes.
    ri::Grid empty;
    CHECK(!empty);
    empty.cell(0, 0, ec);
    CHECK(ec == ri::status::null_argument);
    ri::Grid moved(std::move(g));
    CHECK(!g && moved && moved.cell(1, 1, ec).count == 40 && !ec);
    CHECK(!g.set_pose(ri::col_major, {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}, ec) &&
          ec == ri::status::null_argument);
    std::printf("cpp-noexcept: %u passed, %u failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
