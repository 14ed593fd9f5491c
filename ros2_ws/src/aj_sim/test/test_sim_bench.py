"""aj_sim.bench: the env core's throughput lines (figures printed, never asserted)."""

from aj_sim import bench, native


def test_bench_env_measures_the_kernel_and_its_python_baseline_in_one_run():
    lines = []
    results = bench.bench_env(repeats=2, intervals=30, world='open_room', out=lines.append)
    assert set(results) == {'substep', 'substep (pure Python)', 'exact'}
    for low, median in results.values():
        assert 0 < low <= median
    assert len(lines) == 3 and 'C kernel / Python' in lines[1]


def test_bench_env_says_when_the_kernel_is_off():
    lines = []
    with native.disabled():
        results = bench.bench_env(repeats=1, intervals=10, world='open_room', out=lines.append)
    assert set(results) == {'substep', 'exact'}
    assert 'unavailable' in lines[0]

