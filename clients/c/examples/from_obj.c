/*
 * from_obj.c: a cloth read from an OBJ file, kept untangled by the untangle sidecar through the
 * C API (include/untangle.h).
 *
 * A minimal OBJ reader takes `v x y z`, `vt u v` and `f v/vt ...` or `f v/vt/vn ...` lines
 * (1-based or negative indices; polygons split into a fan of triangles) and ignores the rest.
 * Each face corner keeps its own uv, so the mesh goes out with per-corner uvs. The mesh declares
 * a mass for every vertex and the time step, so the answers are in physical units.
 *
 * The simulator is a toy: gravity with air drag, no springs, no contact, so only the
 * corrections change the cloth's shape. Every step it adds the answer's `displacement` (the
 * position-based form; the velocities take gravity only). It stands in for continuous collision
 * detection by limiting how far a vertex may move in one step, and switches that limit off for
 * every vertex the daemon flags, as a simulator switches CCD off there.
 *
 *   Terminal 1:  untangle serve --session demo
 *   Terminal 2:  untangle scene default -o /tmp/default.obj
 *                cc -O2 -Iclients/c/include clients/c/examples/from_obj.c \
 *                   target/release/libuntangle_c.a -lpthread -ldl -lm -o from_obj
 *                ./from_obj /tmp/default.obj demo 300
 *
 * Output: `frame F status S units U pairs P flagged K max_step X` every 20 frames (and every
 * frame not answered ok), then `summary first_pairs P0 last_pairs P1 frames N`. Exit 0 when
 * every frame was answered, 1 on an error (the message names it).
 */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "untangle.h"

#define DT (1.0f / 120.0f) /* seconds */
#define MASS 0.001f        /* kg, every vertex */
#define DRAG 8.0f          /* 1/s */

typedef struct { float *a; size_t n, cap; } floats;
typedef struct { uint32_t *a; size_t n, cap; } indices;

static int push_f(floats *v, float x) {
    if (v->n == v->cap) {
        size_t cap = v->cap ? 2 * v->cap : 256;
        float *a = realloc(v->a, cap * sizeof *a);
        if (!a) return 0;
        v->a = a, v->cap = cap;
    }
    v->a[v->n++] = x;
    return 1;
}

static int push_i(indices *v, uint32_t x) {
    if (v->n == v->cap) {
        size_t cap = v->cap ? 2 * v->cap : 256;
        uint32_t *a = realloc(v->a, cap * sizeof *a);
        if (!a) return 0;
        v->a = a, v->cap = cap;
    }
    v->a[v->n++] = x;
    return 1;
}

/* A 1-based or negative OBJ index to 0-based; -1 when it is not one of the `count` so far. */
static long obj_index(const char *s, char **end, size_t count) {
    long i = strtol(s, end, 10);
    if (*end == s || i == 0) return -1;
    if (i < 0) i += (long)count + 1;
    return i >= 1 && (size_t)i <= count ? i - 1 : -1;
}

/* Reads the OBJ; 0 on success, else prints the line that could not be read. Faces must come
 * after the vertices and uvs they use. */
static int read_obj(const char *path, floats *pos, floats *uv, indices *tri, indices *tri_uv) {
    FILE *f = fopen(path, "r");
    if (!f) { perror(path); return 1; }
    char line[4096];
    long no = 0;
    while (fgets(line, sizeof line, f)) {
        no++;
        char *s = line, *end;
        if (!strchr(line, '\n') && !feof(f)) goto bad; /* longer than the buffer */
        if (strncmp(s, "v ", 2) == 0 || strncmp(s, "vt ", 3) == 0) {
            int is_uv = s[1] == 't', want = is_uv ? 2 : 3;
            s += is_uv ? 3 : 2;
            for (int k = 0; k < want; k++) {
                float x = strtof(s, &end);
                if (end == s || !isfinite(x)) goto bad;
                if (!push_f(is_uv ? uv : pos, x)) goto oom;
                s = end;
            }
        } else if (strncmp(s, "f ", 2) == 0) {
            uint32_t cv[3], ct[3];
            int k = 0;
            s += 2;
            for (;;) {
                while (*s == ' ' || *s == '\t') s++;
                if (*s == '\0' || *s == '\n' || *s == '\r' || *s == '#') break;
                long v = obj_index(s, &end, pos->n / 3);
                if (v < 0 || *end != '/') goto bad; /* no vertex, or no uv: the daemon needs uvs */
                s = end + 1;
                long t = obj_index(s, &end, uv->n / 2);
                if (t < 0) goto bad;
                s = end;
                if (*s == '/') strtol(s + 1, &s, 10); /* the normal: ignored */
                if (k < 3) { cv[k] = (uint32_t)v, ct[k] = (uint32_t)t; k++; }
                else { cv[1] = cv[2], ct[1] = ct[2]; cv[2] = (uint32_t)v, ct[2] = (uint32_t)t; }
                if (k == 3) /* a fan from the first corner */
                    for (int c = 0; c < 3; c++)
                        if (!push_i(tri, cv[c]) || !push_i(tri_uv, ct[c])) goto oom;
            }
            if (k < 3) goto bad;
        }
    }
    fclose(f);
    if (tri->n == 0) { fprintf(stderr, "%s: no faces\n", path); return 1; }
    return 0;
bad:
    fprintf(stderr, "%s:%ld: cannot read (need `v x y z`, `vt u v`, `f v/vt ...`): %s", path, no, line);
    fclose(f);
    return 1;
oom:
    fprintf(stderr, "%s: out of memory\n", path);
    fclose(f);
    return 1;
}

int main(int argc, char **argv) {
    if (argc < 2) { fprintf(stderr, "usage: from_obj FILE.obj [SESSION] [FRAMES]\n"); return 1; }
    const char *session = argc > 2 ? argv[2] : "demo";
    long frames = argc > 3 ? strtol(argv[3], NULL, 10) : 300;
    floats pos = {0}, uv = {0};
    indices tri = {0}, tri_uv = {0};
    if (read_obj(argv[1], &pos, &uv, &tri, &tri_uv)) return 1;
    size_t n = pos.n / 3, nt = tri.n / 3;
    printf("%s: %zu vertices, %zu triangles, %zu uvs\n", argv[1], n, nt, uv.n / 2);

    double edges = 0.0; /* the toy's CCD stand-in: at most half the mean edge length a step */
    for (size_t i = 0; i < tri.n; i++) {
        const float *a = &pos.a[3 * tri.a[i]], *b = &pos.a[3 * tri.a[i % 3 == 2 ? i - 2 : i + 1]];
        edges += sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
    }
    float max_move = (float)(0.5 * edges / (double)tri.n);
    float *vel = calloc(3 * n, sizeof *vel);

    untangle_client *c = NULL;
    untangle_physics physics = {0};
    physics.mass = MASS;
    physics.dt = DT;
    int rc = vel ? untangle_connect(session, 5.0, n, &c) : UNTANGLE_ERR_BAD_ARGUMENT;
    if (rc == UNTANGLE_OK)
        rc = untangle_set_mesh_per_corner_with(c, n, tri.a, tri_uv.a, nt, uv.a, uv.n / 2, &physics);
    uint32_t first_pairs = 0, last_pairs = 0;
    for (long f = 0; rc == UNTANGLE_OK && f < frames; f++) {
        rc = untangle_step(c, (uint64_t)f, pos.a, n);
        if (rc != UNTANGLE_OK && rc != UNTANGLE_ERR_FRAME_REJECTED) break;
        untangle_report r;
        untangle_get_report(c, &r);
        size_t count = 0;
        const untangle_correction *corr = rc == UNTANGLE_OK ? untangle_corrections(c, &count) : NULL;
        if (f == 0) first_pairs = r.intersecting_pairs;
        last_pairs = r.intersecting_pairs;
        if (f % 20 == 0 || rc != UNTANGLE_OK)
            printf("frame %ld status %s units %s pairs %u flagged %u max_step %.3f\n", f,
                   untangle_status_name(r.status),
                   r.units == UNTANGLE_UNITS_PHYSICAL ? "physical" : "response",
                   r.intersecting_pairs, r.flagged_vertices, (double)r.max_step);
        rc = UNTANGLE_OK; /* a rejected frame steps without corrections */
        for (size_t v = 0; v < n; v++) {
            float step[3], len = 0.0f;
            vel[3 * v + 2] -= 9.81f * DT;
            for (int k = 0; k < 3; k++) {
                vel[3 * v + k] *= 1.0f - DRAG * DT;
                step[k] = vel[3 * v + k] * DT + (v < count ? corr[v].displacement[k] : 0.0f);
                len += step[k] * step[k];
            }
            len = sqrtf(len);
            int ccd = !(v < count && corr[v].flags != 0); /* any flag: CCD off for v */
            float s = ccd && len > max_move ? max_move / len : 1.0f;
            for (int k = 0; k < 3; k++) pos.a[3 * v + k] += s * step[k];
        }
    }
    if (rc != UNTANGLE_OK) fprintf(stderr, "from_obj: %s\n", untangle_last_error());
    else printf("summary first_pairs %u last_pairs %u frames %ld\n", first_pairs, last_pairs, frames);
    untangle_free(c);
    free(vel), free(pos.a), free(uv.a), free(tri.a), free(tri_uv.a);
    return rc == UNTANGLE_OK ? 0 : 1;
}
