// Reads a PCD file with PCL and prints the roughest cells of its Roughness Index map.
//
//   ri_pcl_roughest <cloud.pcd> [cell_size_m = 0.2] [clearance_m = 0.09] [top = 10]
//
// The points are taken in the sensor frame and placed in the map by the file's
// VIEWPOINT (PCL's sensor_origin_ and sensor_orientation_; identity if the file has
// none), handed to ri as an Eigen transform. The grid is world-fixed: its cells are the
// squares [i·cell, (i+1)·cell) of the map's x and y, sized to cover the cloud.
//
// Prints one line per cell, roughest first:
//   rank x_m y_m n ri mean_m std_m step95_m
// (x_m, y_m: the cell's centre in the map frame). Exit status 0 on success.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <ri.hpp> // after Eigen: the Eigen overloads of set_extrinsics / set_pose

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <vector>

namespace {

// A world-fixed grid covering the transformed cloud, or an empty ri::Grid (and a
// message) if the cloud has no finite point or the grid would be too large.
ri::Grid grid_for(const pcl::PointCloud<pcl::PointXYZ> &cloud, const Eigen::Isometry3f &to_map,
                  const ri::Config &config)
{
    float lo[2] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity()};
    float hi[2] = {-lo[0], -lo[1]};
    for (const pcl::PointXYZ &p : cloud.points) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
            continue; // ri counts these as non-finite and skips them
        }
        const Eigen::Vector3f m = to_map * p.getVector3fMap();
        for (int a = 0; a < 2; ++a) {
            lo[a] = std::fmin(lo[a], m[a]);
            hi[a] = std::fmax(hi[a], m[a]);
        }
    }
    if (!(lo[0] <= hi[0])) {
        std::fprintf(stderr, "no finite point in the cloud\n");
        return ri::Grid();
    }
    // Whole cells of the map's own lattice, one spare on each side so that a point on
    // the far edge, or one the float transform moves by an ulp, still falls inside.
    const double cell = config.cell_size_m;
    double first[2], count[2];
    for (int a = 0; a < 2; ++a) {
        first[a] = std::floor(lo[a] / cell) - 1.0;
        count[a] = std::floor(hi[a] / cell) + 2.0 - first[a];
    }
    if (count[0] * count[1] > 16.0e6) {
        std::fprintf(stderr, "%.0f x %.0f cells is too many: choose a larger cell size\n",
                     count[0], count[1]);
        return ri::Grid();
    }
    std::error_code ec;
    ri::Grid grid(static_cast<std::uint32_t>(count[0]), static_cast<std::uint32_t>(count[1]),
                  config,
                  {static_cast<float>(first[0] * cell), static_cast<float>(first[1] * cell)}, ec);
    if (ec) {
        std::fprintf(stderr, "ri::Grid: %s\n", ec.message().c_str());
    }
    return grid;
}

double number_arg(int argc, char **argv, int i, double fallback)
{
    if (argc <= i) {
        return fallback;
    }
    char *end = nullptr;
    const double v = std::strtod(argv[i], &end);
    if (end == argv[i] || *end != '\0') {
        std::fprintf(stderr, "argument %d (%s) is not a number\n", i, argv[i]);
        std::exit(2);
    }
    return v;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 2 || argc > 5) {
        std::fprintf(stderr, "usage: %s <cloud.pcd> [cell_size_m] [clearance_m] [top]\n", argv[0]);
        return 2;
    }
    ri::Config config = ri::default_config(); // 0.2 m cells, h = 0.09 m, 30 points
    config.cell_size_m = static_cast<float>(number_arg(argc, argv, 2, config.cell_size_m));
    config.clearance_m = static_cast<float>(number_arg(argc, argv, 3, config.clearance_m));
    const double top = number_arg(argc, argv, 4, 10);
    if (std::error_code ec = ri::validate(config)) {
        std::fprintf(stderr, "%s\n", ec.message().c_str());
        return 2;
    }
    if (!(top >= 1 && top <= 1e6)) {
        std::fprintf(stderr, "top must be between 1 and 1000000\n");
        return 2;
    }

    pcl::PointCloud<pcl::PointXYZ> cloud;
    if (pcl::io::loadPCDFile<pcl::PointXYZ>(argv[1], cloud) != 0) {
        return 1; // PCL has printed why
    }
    const Eigen::Isometry3f to_map =
        Eigen::Translation3f(cloud.sensor_origin_.head<3>()) * cloud.sensor_orientation_;

    // Empty until sized from the cloud: a plain ri::Grid is a valid, empty object.
    ri::Grid grid = grid_for(cloud, to_map, config);
    if (!grid) {
        return 1;
    }
    try {
        grid.set_extrinsics(to_map); // Eigen: any storage order is read correctly
        const ri::IngestStats st = grid.ingest_points(cloud.points); // 16-byte stride, no copy
        const ri::Summary sum = grid.summary();
        std::printf("# %s: %llu points, %llu accepted, %llu non-finite; %u x %u cells of %g m, "
                    "%u valid\n",
                    argv[1], static_cast<unsigned long long>(st.points_in),
                    static_cast<unsigned long long>(st.accepted),
                    static_cast<unsigned long long>(st.non_finite), grid.cols(), grid.rows(),
                    static_cast<double>(config.cell_size_m), sum.valid);

        std::vector<ri::RoughCell> rough(static_cast<std::size_t>(top));
        rough.resize(grid.roughest(rough));
        const ri::Geometry geo = grid.geometry();
        std::printf("# rank x_m y_m n ri mean_m std_m step95_m\n");
        for (std::size_t i = 0; i < rough.size(); ++i) {
            const ri::Cell c = grid.cell(rough[i].col, rough[i].row);
            const double x_m = geo.origin_m[0] + (c.col + 0.5) * geo.cell_size_m;
            const double y_m = geo.origin_m[1] + (c.row + 0.5) * geo.cell_size_m;
            std::printf("%zu %.4f %.4f %u %.6f %.6f %.6f %.6f\n", i + 1, x_m, y_m, c.count,
                        static_cast<double>(c.ri), static_cast<double>(c.mean_m),
                        static_cast<double>(c.std_m),
                        static_cast<double>(grid.step_height_m(c.col, c.row)));
        }
    } catch (const ri::error &e) {
        std::fprintf(stderr, "ri: %s\n", e.what());
        return 1;
    }
    return 0;
}
