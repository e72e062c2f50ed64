#pragma once
// Everything is built with hidden visibility; the core's public classes are exported explicitly so their
// type information (exceptions, dynamic_cast across plugins) is shared by the host and every plugin.
#define AIPPMS_API __attribute__((visibility("default")))
