// lfd-recognizer: one speech recogniser in a process of its own, for lfd-server (see
// lfd/server/recognizer_process.hpp for the protocol on its standard input and output).
#include <cstdio>
#include <cstring>

#include <unistd.h>

#include "lfd/server/recognizer_process.hpp"

int main(int argc, char** argv) {
  if (argc > 1 || ::isatty(0)) {
    std::fprintf(stderr, "usage: lfd-recognizer (started by lfd-server, which speaks to it on its standard input and output)\n");
    return argc > 1 && std::strcmp(argv[1], "--help") == 0 ? 0 : 2;
  }
  // The protocol has the standard output to itself: whatever a library prints goes to the standard error.
  const int out = ::dup(1);
  if (out < 0 || ::dup2(2, 1) < 0) return 1;
  return lfd::server::recognizer_main(0, out);
}
