"""Bad input raises Python exceptions naming the file and key; panics, NaN and Ctrl-C."""

import os
import signal
import threading

import numpy as np
import pytest

import quadsim


def test_a_bad_override_names_the_file_and_key():
    with pytest.raises(ValueError, match=r"hover\.toml.*rates\.control_hz"):
        quadsim.Simulation("hover", ["rates.control_hz=-5"])
    with pytest.raises(ValueError, match=r"duration.*finite"):
        quadsim.Simulation("hover", {"duration": float("nan")})
    with pytest.raises(ValueError, match="unknown"):
        quadsim.Simulation("hover", ["no_such_key=1"])


def test_a_malformed_scenario_file_names_the_file(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("duration = [\n")
    with pytest.raises(ValueError, match="broken.toml"):
        quadsim.Simulation(str(p))
    with pytest.raises(OSError, match="missing.toml"):
        quadsim.Simulation(str(tmp_path / "missing.toml"))


def test_a_fifo_is_refused_without_hanging(tmp_path):
    p = tmp_path / "fifo.toml"
    os.mkfifo(p)
    with pytest.raises(OSError, match="fifo.toml"):
        quadsim.Simulation(str(p))


def test_an_unknown_scenario_controller_or_action():
    with pytest.raises(ValueError, match="not a built-in"):
        quadsim.Simulation("no_such_scenario")
    sim = quadsim.Simulation("hover")
    with pytest.raises(ValueError, match="controller.kind.*unknown controller"):
        sim.controller("no_such_controller")
    with pytest.raises(ValueError, match="action kind"):
        quadsim.Worlds("hover", "hover", 1, action="thrust")
    with pytest.raises(ValueError, match="n = 0"):
        quadsim.Worlds("hover", "hover", 0)
    with pytest.raises(ValueError, match="box_m"):
        quadsim.Worlds("hover", "hover", 1, box_m=float("nan"))
    with pytest.raises(ValueError, match="n = 100000: expected 1 to 65536"):
        quadsim.Worlds("hover", "hover", 100_000)
    with pytest.raises(ValueError, match="threads = 100000"):
        quadsim.Worlds("hover", "hover", 2, threads=100_000)
    with pytest.raises(ValueError, match="threads = 0"):
        quadsim.Worlds("hover", "hover", 2, threads=0)


def test_a_nan_command_is_a_clear_error():
    sim = quadsim.Simulation("hover")
    with pytest.raises(ValueError, match=r"wrench\[2\] is NaN"):
        sim.step(wrench=[1.0, 0.0, float("nan"), 0.0])
    with pytest.raises(ValueError, match="expected 4"):
        sim.step(rotor_speeds=[1.0, 2.0])
    assert sim.status == "running"
    w = quadsim.Worlds("hover", "hover", 2)
    a = np.zeros((2, 4), np.float32)
    a[1, 3] = np.inf
    with pytest.raises(ValueError, match=r"actions\[1, 3\] is inf"):
        w.step(a)
    with pytest.raises(ValueError, match="shape"):
        w.step(np.zeros((3, 4), np.float32))


def test_a_python_controller_that_raises_or_returns_nan_ends_the_episode_with_an_error():
    sim = quadsim.Simulation("hover")

    def bad(view):
        if view["step"] == 5:
            raise ZeroDivisionError("boom")
        return [9.81, 0, 0, 0]

    with pytest.raises(ZeroDivisionError):
        sim.run(bad)
    assert sim.status == "error" and "boom" in sim.reason
    assert sim.summary()["status"] == "error"
    sim.reset()
    # A non-finite command is judged by the simulator, as on the command line: the episode
    # ends with status `error` at the step it was returned, without an exception.
    assert sim.run(lambda view: [float("nan"), 0, 0, 0]) is True
    assert sim.status == "error" and "non-finite" in sim.reason and sim.steps_taken == 0
    sim.reset()
    assert sim.run(lambda view: {"rotor_speeds": [float("inf")] * 4}) is True
    assert sim.status == "error" and "non-finite" in sim.reason
    sim.reset()
    with pytest.raises(ValueError, match="wrench of 3 numbers"):
        sim.run(lambda view: [1, 2, 3])


def test_a_log_too_large_for_memory_is_refused_before_flying():
    # 10^5 s at 400 Hz is 4e7 rows of about 80 columns: 25 GB. record=False flies it.
    with pytest.raises(ValueError, match=r"hover.toml: key `duration`: 40000000 log rows .* record=False"):
        quadsim.Simulation("hover", ["duration=100000"])
    sim = quadsim.Simulation("hover", ["duration=100000"], record=False)
    assert sim.total_steps == 40_000_000
    with pytest.raises(ValueError, match="log rows"):
        quadsim.Simulation("hover").reset(options={"duration": 100000})


def test_a_rust_panic_becomes_a_runtime_error_not_a_panic_exception():
    with pytest.raises(RuntimeError, match="internal error"):
        quadsim._quadsim._panic_for_test()


def test_ctrl_c_interrupts_a_long_step():
    # A process started in the background by a non-interactive shell (as CI runs this) starts
    # with SIGINT ignored, and Python then installs no KeyboardInterrupt handler: install it,
    # as an interactive Python has it. 2,000 s of flight (800,000 steps, several seconds) is
    # far longer than the 0.3 s before the signal, and short enough that a missed signal fails
    # the test instead of hanging it; nothing is recorded, so memory stays flat.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        sim = quadsim.Simulation("hover", ["duration=2000"], record=False)
        timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            sim.step(wrench=[sim.airframe["weight_n"], 0, 0, 0], steps=10**9)
        timer.join()
    finally:
        signal.signal(signal.SIGINT, previous)
    assert sim.status == "interrupted"
    assert 0 < sim.time_s < 2000
