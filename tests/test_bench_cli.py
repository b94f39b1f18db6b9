"""`swarmtrack bench --json` writes the keys of the contract in docs/design.md#command-line-contract
(timings are not asserted)."""
import json

from swarmtrack.cli import main


def test_bench_writes_the_contract_keys(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--repeats", "1", "--frames", "2", "--end-to-end-frames", "3", "--end-to-end-rounds", "2",
                 "--no-binary", "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    lik = r["likelihood"]
    for key in ("cpp_threads_1_evals_per_s", "cpp_threads_2_evals_per_s", "numpy_evals_per_s",
                "samples_per_evaluation", "preset_us_per_evaluation_per_core"):
        assert lik[key] > 0
    assert lik["preset_over_paper"] > 0
    assert r["features_ms_per_frame"] > 0
    assert set(r["trackers"]) == {"pf", "apf", "psopf", "apsopf"}
    for t in r["trackers"].values():
        assert t["fps_threads_1"] > 0 and t["fps_threads_2"] > 0
    assert r["machine"]["cpu_count"] >= 1 and r["settings"]["image"] == "644x488"
    e2e = r["end_to_end"]
    assert e2e["frames"] == 3 and e2e["rounds"] == 2 and "Brown folder" in e2e["source"]
    for name in ("pf", "apf", "psopf", "apsopf"):
        assert e2e[name]["tracker_fps"] > 0 and e2e[name]["end_to_end_fps"] > 0
        assert e2e[name]["tracker_cpu_ms_per_frame"] > 0 and e2e[name]["end_to_end_cpu_ms_per_frame"] > 0
        assert len(e2e[name]["ratios"]) == 2
    one = r["end_to_end_one_thread"]
    assert one["threads"] == 1 and e2e["threads"] == 0
    for name in ("pf", "apf", "psopf", "apsopf"):
        assert one[name]["tracker_fps"] > 0 and one[name]["end_to_end_fps"] > 0
    printed = capsys.readouterr().out
    assert "likelihood:" in printed and "tracker-only / end-to-end" in printed and "one tracker thread" in printed


def test_bench_rejects_bad_arguments(capsys):
    assert main(["bench", "--repeats", "0"]) == 2
    assert "--repeats and --frames must be positive" in capsys.readouterr().err
    assert main(["bench", "--end-to-end-frames", "-1"]) == 2
    assert "--end-to-end-frames" in capsys.readouterr().err
    assert main(["bench", "--end-to-end-rounds", "0"]) == 2
    assert "--end-to-end-rounds must be at least 1, got 0" in capsys.readouterr().err
