// The C++ example of docs/c-and-cpp.md, built by a downstream CMake project against ri::ri_shared.
#include <ri.hpp>

#include <cstdio>
#include <vector>

struct PointXYZ { // the layout of pcl::PointXYZ
    float x, y, z, pad;
};

int main()
{
    try {
        ri::Grid grid(10, 10, ri::default_config(), {0.0f, -1.0f}); // 2 m x 2 m ahead
        grid.set_extrinsics({0.0f, 0.0f, 0.5f}, 0.0f, 0.0f, 0.0f);   // sensor 0.5 m up

        std::vector<PointXYZ> cloud;
        for (int i = 0; i < 40; ++i) {
            cloud.push_back({0.25f + 0.001f * i, 0.1f, -0.5f + ((i % 2) ? 0.01f : -0.01f), 0.0f});
        }
        ri::IngestStats stats = grid.ingest_points(cloud); // stride 16, no copy

        unsigned valid = 0;
        for (const ri::Cell &c : grid.cells()) {
            if (c.valid()) {
                std::printf("ri %s: cell (%u, %u): n = %u, RI = %.3f, step %.3f m\n", ri::version(),
                            c.col, c.row, c.count, c.ri, grid.step_height_m(c.col, c.row));
                ++valid;
            }
        }
        return (stats.accepted == 40 && valid == 1) ? 0 : 1;
    } catch (const ri::error &e) {
        std::fprintf(stderr, "ri: %s\n", e.what());
        return 1;
    }
}
