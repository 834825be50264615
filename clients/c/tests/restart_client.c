/*
 * restart_client.c: a C simulator loop that outlives its daemon.
 *
 *   restart_client SESSION TIMEOUT_S
 *
 * Connects, sends a 6 x 6 sheet and steps it as fast as answers come. When a step fails it must
 * be UNTANGLE_ERR_TIMEOUT within the timeout (the daemon was killed); the program then keeps
 * sending its mesh again until a restarted daemon accepts it (at most 30 s) and steps 20 more
 * frames, each answered ok. Lines on stdout, flushed at once, for the test to follow:
 *
 *   stepping                    after the first 10 answered frames
 *   timeout FRAME MS            the failed step and how long it took
 *   resumed ATTEMPTS            the mesh was accepted again
 *   done FRAMES                 20 frames answered after the restart (exit 0)
 *
 * Anything else exits 1 with a message naming the error.
 */

#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "untangle.h"

#define N 6
#define V (N * N)
#define T (2 * (N - 1) * (N - 1))

static double now_ms(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

static int fail(const char *what, int32_t rc) {
    fprintf(stderr, "restart_client: %s: code %d: %s\n", what, (int)rc, untangle_last_error());
    return 1;
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: restart_client SESSION TIMEOUT_S\n");
        return 2;
    }
    double timeout_s = atof(argv[2]);
    static uint32_t tri[T][3];
    static float uv[V][2], pos[V][3];
    int t = 0;
    for (int j = 0; j < N; j++) {
        for (int i = 0; i < N; i++) {
            int v = j * N + i;
            uv[v][0] = (float)i / (N - 1);
            uv[v][1] = (float)j / (N - 1);
            pos[v][0] = uv[v][0];
            pos[v][1] = uv[v][1];
            pos[v][2] = 0.0f;
            if (i + 1 < N && j + 1 < N) {
                uint32_t a = (uint32_t)v;
                tri[t][0] = a; tri[t][1] = a + 1; tri[t][2] = a + N + 1; t++;
                tri[t][0] = a; tri[t][1] = a + N + 1; tri[t][2] = a + N; t++;
            }
        }
    }
    untangle_client *c = NULL;
    int32_t rc = untangle_connect(argv[1], timeout_s, V, &c);
    if (rc != UNTANGLE_OK) return fail("connect", rc);
    rc = untangle_set_mesh(c, &tri[0][0], T, &uv[0][0], V);
    if (rc != UNTANGLE_OK) return fail("set_mesh", rc);

    /* Step until the daemon dies under us. */
    uint64_t frame = 0;
    for (;;) {
        frame++;
        pos[0][2] = 0.001f * (float)(frame % 100);
        double t0 = now_ms();
        rc = untangle_step(c, frame, &pos[0][0], V);
        double took = now_ms() - t0;
        if (rc == UNTANGLE_OK) {
            if (frame == 10) {
                printf("stepping\n");
                fflush(stdout);
            }
            continue;
        }
        if (rc != UNTANGLE_ERR_TIMEOUT) return fail("step while the daemon lived", rc);
        if (frame <= 10) return fail("timed out before 10 frames were answered", rc);
        printf("timeout %llu %.0f\n", (unsigned long long)frame, took);
        fflush(stdout);
        break;
    }

    /* Resume: send the mesh again until a restarted daemon accepts it. */
    double deadline = now_ms() + 30e3;
    int attempts = 0;
    for (;;) {
        attempts++;
        rc = untangle_set_mesh(c, &tri[0][0], T, &uv[0][0], V);
        if (rc == UNTANGLE_OK) break;
        if (rc != UNTANGLE_ERR_TIMEOUT && rc != UNTANGLE_ERR_NO_DAEMON && rc != UNTANGLE_ERR_IPC)
            return fail("set_mesh after the kill", rc);
        if (now_ms() > deadline) return fail("no daemon took over within 30 s", rc);
        struct timespec pause = {0, 20 * 1000 * 1000};
        nanosleep(&pause, NULL);
    }
    printf("resumed %d\n", attempts);
    fflush(stdout);
    for (int k = 1; k <= 20; k++) {
        rc = untangle_step(c, frame + (uint64_t)k, &pos[0][0], V);
        if (rc != UNTANGLE_OK) return fail("step after the restart", rc);
        untangle_report report;
        rc = untangle_get_report(c, &report);
        if (rc != UNTANGLE_OK) return fail("get_report", rc);
        if (report.status != 0 || report.frame != frame + (uint64_t)k) {
            fprintf(stderr, "restart_client: frame %llu answered with status %u for frame %llu\n",
                    (unsigned long long)(frame + k), report.status,
                    (unsigned long long)report.frame);
            return 1;
        }
    }
    printf("done 20\n");
    fflush(stdout);
    untangle_free(c);
    return 0;
}
