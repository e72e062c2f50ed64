#include <cstdio>
#include "aippms/version.hpp"
int main() { std::printf("aippms %s\n", AIPPMS_VERSION_STRING); return 0; }
