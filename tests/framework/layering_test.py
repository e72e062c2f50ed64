#!/usr/bin/env python3
"""The modules' layering (docs/architecture.md): core <- gp <- search <- run <- host. A header or source of
a module includes only its own module and those below it; no plugin includes a host header or links the
host library. A change that breaks the picture fails this test with the file and the include.

    layering_test.py SOURCE_DIR PLUGIN_DIR
"""
import os
import re
import subprocess
import sys

ORDER = ["core", "gp", "search", "run", "host"]
INCLUDE = re.compile(r'#include\s*[<"]aippms/([a-z_]+)/([a-z_]+)\.hpp[>"]')


def includes(path):
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            m = INCLUDE.search(line)
            if m:
                yield number, m.group(1), f"aippms/{m.group(1)}/{m.group(2)}.hpp"


def main():
    source, plugin_dir = sys.argv[1], sys.argv[2]
    problems = []
    framework = os.path.join(source, "framework")
    checked = 0
    for kind in ("include/aippms", "src"):
        for module in ORDER:
            folder = os.path.join(framework, kind, module)
            if not os.path.isdir(folder):
                problems.append(f"{folder}: the module's folder is missing")
                continue
            for name in sorted(os.listdir(folder)):
                path = os.path.join(folder, name)
                checked += 1
                for number, target, header in includes(path):
                    if target not in ORDER:
                        problems.append(f"{path}:{number}: {header} is in no module ({', '.join(ORDER)})")
                    elif ORDER.index(target) > ORDER.index(module):
                        problems.append(f"{path}:{number}: module {module} includes {header}, of the higher "
                                        f"module {target}")
    # Headers outside the module folders would escape the check.
    for name in os.listdir(os.path.join(framework, "include/aippms")):
        if name.endswith(".hpp"):
            problems.append(f"framework/include/aippms/{name}: a header outside the module folders")
    for top in ("plugins", "problems", "solvers"):
        for dirpath, _, files in os.walk(os.path.join(source, top)):
            for name in files:
                if name.endswith((".cpp", ".hpp")):
                    path = os.path.join(dirpath, name)
                    checked += 1
                    for number, target, header in includes(path):
                        if target == "host":
                            problems.append(f"{path}:{number}: a plugin includes {header} (the host is not the SDK)")
    plugins = [os.path.join(plugin_dir, f) for f in sorted(os.listdir(plugin_dir)) if f.endswith(".so")]
    if not plugins:
        problems.append(f"{plugin_dir}: no plugin to check")
    for plugin in plugins:
        dynamic = subprocess.run(["readelf", "-d", plugin], capture_output=True, text=True).stdout
        if "libaippms_host" in dynamic:
            problems.append(f"{plugin}: a plugin links libaippms_host")
        if "libaippms.so" not in dynamic:
            problems.append(f"{plugin}: a plugin that does not link libaippms")
    for p in problems:
        print(f"layering: {p}", file=sys.stderr)
    print(f"layering: {checked} files and {len(plugins)} plugins checked, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
