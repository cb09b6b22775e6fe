/* The C example of docs/c-and-cpp.md, built by a downstream project (CMake and pkg-config). */
#include <ri.h>

#include <stdio.h>
#include <stdlib.h>

int main(void)
{
    ri_config config = ri_config_default(); /* 0.2 m cells, h = 0.09 m, 30 points */
    ri_grid *grid = NULL;
    ri_ingest_stats stats;
    ri_cell cell;
    float xyz[3 * 40]; /* interleaved x, y, z in the sensor frame, metres */
    ri_status s;
    int i;

    /* 10 x 10 cells ahead of the vehicle; the sensor 0.5 m above the vehicle origin. */
    s = ri_grid_new(10, 10, &config, 0.0f, -1.0f, &grid);
    if (s != RI_STATUS_OK) {
        fprintf(stderr, "ri_grid_new: %s\n", ri_status_str(s));
        return EXIT_FAILURE;
    }
    ri_grid_set_extrinsics_rpy(grid, 0.0f, 0.0f, 0.5f, 0.0f, 0.0f, 0.0f);

    for (i = 0; i < 40; i++) { /* a +-1 cm ripple in cell (1, 5) */
        xyz[3 * i + 0] = 0.25f + 0.001f * (float)i;
        xyz[3 * i + 1] = 0.1f;
        xyz[3 * i + 2] = -0.5f + ((i % 2) ? 0.01f : -0.01f);
    }
    s = ri_grid_ingest(grid, &xyz[0], &xyz[1], &xyz[2], 40, 3 * sizeof(float), &stats);
    if (s == RI_STATUS_OK) {
        s = ri_grid_cell(grid, 1, 5, &cell);
    }
    if (s != RI_STATUS_OK || cell.state != RI_CELL_STATE_VALID) {
        fprintf(stderr, "ri: %s\n", ri_status_str(s));
        ri_grid_free(grid);
        return EXIT_FAILURE;
    }
    printf("ri %s: %llu points accepted, cell (1, 5): n = %u, RI = %.3f\n", ri_version(),
           (unsigned long long)stats.accepted, cell.count, cell.ri);
    ri_grid_free(grid);
    return (cell.count == 40 && cell.ri > 0.11f && cell.ri < 0.115f) ? EXIT_SUCCESS : EXIT_FAILURE;
}
