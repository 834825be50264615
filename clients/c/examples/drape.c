/*
 * drape.c: a small mass-spring cloth simulation coupled to the untangle sidecar through the
 * C API (include/untangle.h).
 *
 * Two square sheets start tangled: sheet B is tilted and pierces sheet A. Both fall under
 * gravity onto a sphere. The mesh declares the vertex mass and the time step, so the daemon
 * answers in physical units: every frame the positions go to the daemon, which answers with a
 * force per vertex for this one step; the forces are applied as sent (acceleration = force /
 * mass over the step), and the frame's intersecting triangle pairs are printed.
 * This toy has no collision handling of its own (no self-collision, no CCD to switch off), so
 * it shows the C API's exchange rather than a lasting result: the first tangle comes apart while
 * the sheets fall, but once they crumple on the sphere nothing stops them passing through each
 * other again, and the daemon answers those new intersections.
 *
 *   Terminal 1:  untangle serve --session demo
 *   Terminal 2:  cc -O2 -Iclients/c/include clients/c/examples/drape.c \
 *                   target/release/libuntangle_c.a -lpthread -ldl -lm -o drape
 *                ./drape demo 200
 *
 * Output: one line per frame,
 * `frame F status S units U pairs P flagged K max_force M max_step X`; the last line is
 * `summary first_pairs P0 last_pairs P1 frames N`. Exit 0 when every frame was answered, 1 on
 * an error (the message names it).
 */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "untangle.h"

#define N 12                 /* vertices per side of each sheet */
#define SHEET (N * N)
#define V (2 * SHEET)
#define T (2 * 2 * (N - 1) * (N - 1))
#define DT (1.0f / 120.0f)
#define MASS 0.01f /* kg, every vertex */
#define ITERATIONS 8

typedef struct {
    float x[V][3];     /* positions */
    float prev[V][3];  /* previous positions (Verlet) */
    float force[V][3]; /* untangling forces of this frame */
    uint32_t flags[V];
    uint32_t tri[T][3];
    float uv[V][2];
    int edges[V * 4][2];
    float rest[V * 4];
    int edge_count;
} cloth;

static void add_edge(cloth *c, int a, int b) {
    float d[3];
    for (int k = 0; k < 3; k++) d[k] = c->x[a][k] - c->x[b][k];
    c->edges[c->edge_count][0] = a;
    c->edges[c->edge_count][1] = b;
    c->rest[c->edge_count] = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    c->edge_count++;
}

static void build(cloth *c) {
    const float size = 1.0f;
    int t = 0;
    for (int s = 0; s < 2; s++) {
        for (int j = 0; j < N; j++) {
            for (int i = 0; i < N; i++) {
                int v = s * SHEET + j * N + i;
                float u = (float)i / (N - 1), w = (float)j / (N - 1);
                c->uv[v][0] = u + 2.0f * (float)s; /* the sheets apart in uv space */
                c->uv[v][1] = w;
                if (s == 0) { /* A: horizontal at height 1 */
                    c->x[v][0] = (u - 0.5f) * size;
                    c->x[v][1] = (w - 0.5f) * size;
                    c->x[v][2] = 1.0f;
                } else { /* B: tilted by 60 degrees, through A's middle */
                    c->x[v][0] = (u - 0.5f) * 0.8f * size;
                    c->x[v][1] = (w - 0.5f) * 0.5f * size + 0.013f;
                    c->x[v][2] = 1.0f + (w - 0.5f) * 0.87f * size;
                }
            }
        }
        for (int j = 0; j + 1 < N; j++) {
            for (int i = 0; i + 1 < N; i++) {
                uint32_t a = s * SHEET + j * N + i, b = a + 1, cc = a + N, d = a + N + 1;
                c->tri[t][0] = a; c->tri[t][1] = b; c->tri[t][2] = d; t++;
                c->tri[t][0] = a; c->tri[t][1] = d; c->tri[t][2] = cc; t++;
            }
        }
    }
    c->edge_count = 0;
    for (int s = 0; s < 2; s++) {
        for (int j = 0; j < N; j++) {
            for (int i = 0; i < N; i++) {
                int a = s * SHEET + j * N + i;
                if (i + 1 < N) add_edge(c, a, a + 1);
                if (j + 1 < N) add_edge(c, a, a + N);
                if (i + 1 < N && j + 1 < N) add_edge(c, a, a + N + 1);
            }
        }
    }
    memcpy(c->prev, c->x, sizeof c->x);
}

/* One Verlet step: gravity and the untangling forces (added for this one step, as sent), then
 * edge-length and sphere constraints. */
static void simulate(cloth *c) {
    for (int v = 0; v < V; v++) {
        for (int k = 0; k < 3; k++) {
            float a = c->force[v][k] / MASS + (k == 2 ? -9.81f : 0.0f);
            float x = c->x[v][k];
            c->x[v][k] += 0.99f * (x - c->prev[v][k]) + a * DT * DT;
            c->prev[v][k] = x;
        }
    }
    for (int it = 0; it < ITERATIONS; it++) {
        for (int e = 0; e < c->edge_count; e++) {
            int a = c->edges[e][0], b = c->edges[e][1];
            float d[3], len = 0.0f;
            for (int k = 0; k < 3; k++) { d[k] = c->x[b][k] - c->x[a][k]; len += d[k] * d[k]; }
            len = sqrtf(len);
            if (len <= 0.0f) continue;
            float corr = 0.5f * (len - c->rest[e]) / len;
            for (int k = 0; k < 3; k++) { c->x[a][k] += corr * d[k]; c->x[b][k] -= corr * d[k]; }
        }
        for (int v = 0; v < V; v++) { /* a sphere of radius 0.35 at the origin, and the floor */
            float r = sqrtf(c->x[v][0] * c->x[v][0] + c->x[v][1] * c->x[v][1] + c->x[v][2] * c->x[v][2]);
            if (r < 0.35f && r > 0.0f)
                for (int k = 0; k < 3; k++) c->x[v][k] *= 0.35f / r;
            if (c->x[v][2] < -0.5f) c->x[v][2] = -0.5f;
        }
    }
}

/* Writes the positions straight into the loaned shared-memory sample. */
static void fill_positions(void *user, float *positions, size_t vertex_count) {
    const cloth *c = (const cloth *)user;
    memcpy(positions, c->x, vertex_count * 3 * sizeof(float));
}

int main(int argc, char **argv) {
    const char *session = argc > 1 ? argv[1] : "demo";
    long frames = argc > 2 ? strtol(argv[2], NULL, 10) : 200;
    if (frames <= 0) frames = 200;

    static cloth c;
    build(&c);

    untangle_client *client = NULL;
    if (untangle_connect(session, 5.0, V, &client) != UNTANGLE_OK) {
        fprintf(stderr, "drape: %s\n", untangle_last_error());
        return 1;
    }
    /* The masses (one for all: `masses` NULL) and the time step: the corrections come in
     * physical units. Per-vertex masses would go in `physics.masses` (V floats, 0 = pinned). */
    untangle_physics physics = {0};
    physics.mass = MASS;
    physics.dt = DT;
    if (untangle_set_mesh_with(client, &c.tri[0][0], T, &c.uv[0][0], V, &physics) != UNTANGLE_OK) {
        fprintf(stderr, "drape: set_mesh: %s\n", untangle_last_error());
        untangle_free(client);
        return 1;
    }

    uint32_t first_pairs = 0, last_pairs = 0;
    for (long f = 0; f < frames; f++) {
        int rc = untangle_step_with(client, (uint64_t)f, fill_positions, &c);
        untangle_report report;
        if (rc != UNTANGLE_OK && rc != UNTANGLE_ERR_FRAME_REJECTED) {
            fprintf(stderr, "drape: frame %ld: %s\n", f, untangle_last_error());
            untangle_free(client);
            return 1;
        }
        if (untangle_get_report(client, &report) != UNTANGLE_OK) {
            fprintf(stderr, "drape: report: %s\n", untangle_last_error());
            untangle_free(client);
            return 1;
        }
        if (rc == UNTANGLE_OK) {
            size_t n = 0;
            const untangle_correction *corr = untangle_corrections(client, &n);
            if (corr == NULL || n != V) {
                fprintf(stderr, "drape: %zu corrections for %d vertices\n", n, V);
                untangle_free(client);
                return 1;
            }
            /* The same numbers, copied out (either way works). This integrator takes forces;
             * a position-based one would take the displacements instead, never both. */
            untangle_copy_corrections(client, &c.force[0][0], NULL, NULL, c.flags, V);
        } else {
            memset(c.force, 0, sizeof c.force);
            fprintf(stderr, "drape: frame %ld answered %s: %s\n", f,
                    untangle_status_name(report.status), untangle_result_reason(client));
        }
        float max_force = 0.0f;
        for (int v = 0; v < V; v++) {
            float m = sqrtf(c.force[v][0] * c.force[v][0] + c.force[v][1] * c.force[v][1] +
                            c.force[v][2] * c.force[v][2]);
            if (m > max_force) max_force = m;
        }
        if (f == 0) first_pairs = report.intersecting_pairs;
        last_pairs = report.intersecting_pairs;
        printf("frame %ld status %s units %s pairs %u flagged %u max_force %g max_step %g\n", f,
               untangle_status_name(report.status),
               report.units == UNTANGLE_UNITS_PHYSICAL ? "physical" : "response",
               report.intersecting_pairs, report.flagged_vertices, (double)max_force,
               (double)report.max_step);
        simulate(&c);
    }
    printf("summary first_pairs %u last_pairs %u frames %ld\n", first_pairs, last_pairs, frames);
    untangle_free(client);
    return 0;
}
