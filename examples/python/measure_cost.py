"""What a problem written in Python costs: Tiger and RockSample(7,8) in Python (tiger.py, rocksample.py)
against the C++ `tiger` and `rocksample` plugins, same solver, same settings, same seeds, one trial at a
time. Prints per configuration the planning time per step (wall, the trials' planning_ms_mean), the
process CPU time per step, the discounted return with its standard error, and the Python/C++ ratios.

    PYTHONPATH=build/python python3 examples/python/measure_cost.py [--quick]
"""
import argparse
import time

import aippms
from rocksample import RockSample
from tiger import Tiger


def measure(problem, solver, settings, trials):
    start = time.process_time()
    results = aippms.run(problem=problem, solver=solver, settings=settings, trials=trials, seed=1, jobs=1)
    cpu = time.process_time() - start
    steps = sum(t["steps"] for t in results.trials)
    s = results.summary
    return {"planning_ms": sum(t["planning_ms_mean"] * t["steps"] for t in results.trials) / steps,
            "cpu_ms": 1000.0 * cpu / steps, "return": s["discounted_reward_mean"],
            "se": s["discounted_reward_standard_error"], "label": s["label"]}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="a few trials at small budgets (CI)")
    quick = parser.parse_args().quick
    cases = [
        ("Tiger", Tiger(), "tiger", {}, "pomcp", 1000, 100),
        ("Tiger", Tiger(), "tiger", {}, "pomcpow", 1000, 100),
        ("RockSample(7,8)", RockSample(), "rocksample", {"size": 7, "rocks": 8}, "pomcp", 500, 20),
        ("RockSample(7,8)", RockSample(), "rocksample", {"size": 7, "rocks": 8}, "pomcpow", 500, 10),
    ]
    print(f"{'problem':<16} {'solver':<8} {'queries':>7} {'trials':>6}  {'C++ ms/step':>11} {'Py ms/step':>10} "
          f"{'ratio':>6} {'CPU ratio':>9}  {'C++ return':>15} {'Python return':>15}")
    for title, python_problem, plugin, plugin_settings, solver, queries, trials in cases:
        if quick:
            queries, trials = 50, 2
        # The random rollout and no prior in both: the plugin suggests its own default policy and a prior from
        # its history knowledge, which a Python problem lacks.
        settings = {"tree_queries": queries, "rollout": "random", "preferred_actions": False}
        cpp = measure(plugin, solver, {**plugin_settings, **settings}, trials)
        py = measure(python_problem, solver, settings, trials)
        print(f"{title:<16} {solver:<8} {queries:>7} {trials:>6}  {cpp['planning_ms']:>11.3f} {py['planning_ms']:>10.3f} "
              f"{py['planning_ms'] / cpp['planning_ms']:>6.1f} {py['cpu_ms'] / cpp['cpu_ms']:>9.1f}  "
              f"{cpp['return']:>7.2f} ± {cpp['se']:<5.2f} {py['return']:>7.2f} ± {py['se']:<5.2f}")


if __name__ == "__main__":
    main()
