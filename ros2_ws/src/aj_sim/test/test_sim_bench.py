"""aj_sim.bench: the env core's throughput lines (figures printed, never asserted) and the
random agent's episode lengths."""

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


def test_random_agent_steps_are_seeded():
    first = bench.random_agent_steps(world='open_room', episodes=3, seed=4)
    assert first == bench.random_agent_steps(world='open_room', episodes=3, seed=4)
    assert len(first) == 3 and all(n > 0 for n in first)
