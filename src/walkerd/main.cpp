// walkerd: the controller daemon of the walker (SPEC §10). Under construction (issue 11):
// this entry point only answers --version until the loop lands.
#include <cstdio>
#include <cstring>

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "--version") == 0) {
    std::printf("walkerd %s\n", WALKERD_VERSION);
    return 0;
  }
  std::fprintf(stderr, "walkerd: not yet usable (issue 11 in progress)\n");
  return 2;
}
