"""Exploration over ROS: a gripper that tries the candidate the service
advises under MODE_LEARN holds more grasps, sooner, than one that always
takes the top-ranked candidate (MODE_EXPLOIT). Both are the rclpy example
client (examples/rclpy/grasp_client.py), each against a learner of its own.
"""

import subprocess
import sys
from pathlib import Path

from conftest import NodeProcess

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "rclpy"
sys.path.insert(0, str(EXAMPLE))

import grasp_client  # noqa: E402

TRIALS = 150
WINDOW = 20


def first_good_window(results, rate=0.5):
    """The trial at which the success rate over the last WINDOW trials first reaches `rate`."""
    for end in range(WINDOW, len(results) + 1):
        if sum(results[end - WINDOW:end]) >= rate * WINDOW:
            return end
    return None


def test_following_the_advice_learns_sooner(rclpy_node, ros_env, tmp_path):
    from darling_grasp_msgs.srv import GraspFeasibility

    runs = {}
    for name, mode in [("exploit", GraspFeasibility.Request.MODE_EXPLOIT),
                       ("learn", GraspFeasibility.Request.MODE_LEARN)]:
        (tmp_path / name).mkdir()
        learner = NodeProcess("feasibility_node",
                              ["--ros-args", "-r", f"__ns:=/{name}", "-p", "persist:=false",
                               "-p", "rebuild_every:=5"],
                              ros_env, tmp_path / name)
        try:
            runs[name] = grasp_client.run(rclpy_node, f"/{name}", mode, TRIALS, seed=7, source=name)
        finally:
            assert learner.stop() == 0, learner.text()
    exploit, learn = runs["exploit"], runs["learn"]
    half = TRIALS // 2
    summary = (f"held: exploit {sum(exploit)}/{TRIALS} (second half {sum(exploit[half:])}), "
               f"learn {sum(learn)}/{TRIALS} (second half {sum(learn[half:])}); first {WINDOW}-trial window "
               f"at 50%: exploit {first_good_window(exploit)}, learn {first_good_window(learn)}")
    print(summary)
    assert sum(learn[half:]) > sum(exploit[half:]), summary
    assert first_good_window(learn) is not None, summary
    assert first_good_window(exploit) is None or first_good_window(learn) < first_good_window(exploit), summary


def test_the_example_runs_as_a_script(ros_env, tmp_path):
    learner = NodeProcess("feasibility_node", ["--ros-args", "-r", "__ns:=/example", "-p", "persist:=false"],
                          ros_env, tmp_path)
    try:
        out = subprocess.run([sys.executable, str(EXAMPLE / "grasp_client.py"), "--namespace", "/example",
                              "--trials", "20"], env=ros_env, capture_output=True, text=True, timeout=120)
    finally:
        assert learner.stop() == 0, learner.text()
    assert out.returncode == 0, out.stderr
    assert "learn: " in out.stdout and "grasps held" in out.stdout, out.stdout
