// Compiled and linked as C++ by tests/c_example.rs: the header works from C++ (extern "C").
#include "untangle.h"

#include <cstdio>
#include <cstring>

int main(int argc, char **argv) {
    const char *session = argc > 1 ? argv[1] : "no-such-session";
    untangle_client *c = nullptr;
    int rc = untangle_connect(session, 0.2, 0, &c);
    std::printf("rc %d status0 %s error %s\n", rc, untangle_status_name(0), untangle_last_error());
    untangle_free(c);
    return rc == UNTANGLE_ERR_NO_DAEMON && c == nullptr && std::strstr(untangle_last_error(), session) ? 0 : 1;
}
