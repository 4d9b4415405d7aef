"""servobench.suite: a suite run from Python with an in-process law beside a built-in one.
The numpy point IBVS twists as the built-in law does (within 1e-9, test_env.py), so on the
same episodes neither beats the other: the probability of improvement is exactly 1/2."""
import json
import os

import servobench
from servobench.experts import point_ibvs

SUITES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "suites")


def test_a_python_law_runs_on_a_suite_and_ties_with_the_built_in_law(tmp_path):
    with open(os.path.join(SUITES, "servobench-v1.json")) as f:
        v1 = json.load(f)
    v1["suite"] = "python-test"
    v1["tasks"] = v1["tasks"][:2]                      # two tasks, their pinned starts as they are
    v1["conditions"] = {"none": v1["conditions"]["none"]}
    suite = tmp_path / "python-test.json"
    suite.write_text(json.dumps(v1))
    card = servobench.suite(tmp_path / "out", [{"callable": point_ibvs, "depth": "dense"},
                                               {"name": "point_ibvs", "depth": "truth"}],
                            suite=str(suite), quick=True, jobs=2)
    laws = card["laws"]
    mine = next(k for k in laws if k.startswith("python"))
    assert len(laws[mine]["cells"]) == 2
    assert sum(c["success"]["n"] for c in laws[mine]["cells"]) == 6   # 2 tasks x 3 thirds
    improvement = next(p for p in card["probability_of_improvement"] if p["law"] == mine)
    assert improvement["pairs"] == 6
    assert improvement["probability"] == 0.5
    assert (tmp_path / "out" / "scorecard.json").exists()
    assert card["not_applicable"] == []
