// Compiled and linked as C++ by tests/c_example.rs: the header works from C++ (extern "C"), and
// its structs have the protocol's layout.
#include "untangle.h"

#include <cstddef>
#include <cstdio>
#include <cstring>

// The corrections are read in place from shared memory: the protocol's VertexCorrection.
static_assert(sizeof(untangle_correction) == 40, "untangle_correction is 40 bytes");
static_assert(alignof(untangle_correction) == 4, "untangle_correction is 4-aligned");
static_assert(offsetof(untangle_correction, force) == 0, "force at 0");
static_assert(offsetof(untangle_correction, velocity) == 12, "velocity at 12");
static_assert(offsetof(untangle_correction, displacement) == 24, "displacement at 24");
static_assert(offsetof(untangle_correction, flags) == 36, "flags at 36");
// The structs passed by pointer have the library's layout (its const asserts say the same).
static_assert(sizeof(untangle_physics) == 24, "untangle_physics is 24 bytes");
static_assert(offsetof(untangle_physics, self_contact) == 20, "self_contact at 20");
static_assert(sizeof(untangle_report) == 152, "untangle_report is 152 bytes");
static_assert(offsetof(untangle_report, kept_apart) == 68, "kept_apart at 68");
static_assert(offsetof(untangle_report, max_step) == 148, "max_step at 148");
static_assert(UNTANGLE_SELF_CONTACT_DAEMON == 1, "self_contact daemon is 1");

int main(int argc, char **argv) {
    const char *session = argc > 1 ? argv[1] : "no-such-session";
    untangle_client *c = nullptr;
    int rc = untangle_connect(session, 0.2, 0, &c);
    std::printf("rc %d status0 %s error %s\n", rc, untangle_status_name(0), untangle_last_error());
    bool ok = rc == UNTANGLE_ERR_NO_DAEMON && c == nullptr && std::strstr(untangle_last_error(), session);
    untangle_physics physics = {};
    physics.mass = 0.001f;
    physics.dt = 0.002f;
    int rc_mesh = untangle_set_mesh_with(c, nullptr, 0, nullptr, 0, &physics);
    int rc_dt = untangle_set_dt(c, 0.002f);
    std::printf("set_mesh_with %d set_dt %d %s\n", rc_mesh, rc_dt, untangle_status_name(12));
    ok = ok && rc_mesh == UNTANGLE_ERR_BAD_ARGUMENT && rc_dt == UNTANGLE_ERR_BAD_ARGUMENT &&
         std::strcmp(untangle_status_name(12), "bad_physics") == 0;
    untangle_free(c);
    return ok ? 0 : 1;
}
