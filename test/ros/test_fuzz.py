"""Bounded fuzzing of a real grasp_analyzer process (issue 11): the corpus of test/ros/
fuzz_corpus.py (malformed and oversized evaluate_grasp requests, hand_pose and joint_states
messages) in bursts, valid requests interleaved. Checks: every request answered; each bad one
success false with a message naming its field; answers and log lines bounded in size; the valid
requests answered as the in-process engine answers them; the server's resident memory back
within 10 % of its level before the burst; the server alive and its topic path still working.
"""

import pathlib
import sys
import time

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import fuzz_corpus as corpus

from grasp_quality.defaults import MAX_MESSAGE_LENGTH
from grasp_quality.engine import Engine
from grasp_quality_msgs.msg import GraspQuality
from grasp_quality_msgs.srv import EvaluateGrasp
from grasp_quality_node.params import service_qos

pytestmark = pytest.mark.ros

CONFIG = pathlib.Path(__file__).resolve().parents[2] / "config"
#: Longest answer message a refusal may have: excerpts keep them to a few hundred characters.
ANSWER_BOUND = 1000
#: Longest log line (a warning is at most MAX_MESSAGE_LENGTH, plus the logger's prefix).
LOG_LINE_BOUND = MAX_MESSAGE_LENGTH + 200


def rss_kb(pid):
    """VmRSS of process `pid`, kB (/proc/PID/status)."""
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError(f"no VmRSS for {pid}")


def settled_rss_kb(pid, quiet=1.0, timeout=10.0):
    """RSS once it has stopped falling (freed memory returns to the system in steps)."""
    last, deadline = rss_kb(pid), time.monotonic() + timeout
    while time.monotonic() < deadline:
        time.sleep(quiet)
        now = rss_kb(pid)
        if now >= last:
            return now
        last = now
    return last


@pytest.fixture(scope="module")
def fuzzed(module_launcher, ros):
    proc = module_launcher(
        "grasp_analyzer", namespace="/fuzz", params_file=CONFIG / "analyzer.yaml"
    )
    ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    # a client of the service's own depth: with the default 10, answers beyond the 10th in
    # flight are dropped on the client's side
    client = ros.node.create_client(
        EvaluateGrasp, proc.name_of("evaluate_grasp"), qos_profile=service_qos()
    )
    assert client.wait_for_service(timeout_sec=10)
    return proc, client


@pytest.fixture(scope="module")
def expected():
    """The valid request's answer, from the engine in this process."""
    g = corpus.GOOD
    return Engine(None).evaluate(
        g["hand"], g["object"], g["position"], g["quaternion"], g["joints"]
    )


def _check_valid(response, expected):
    q = expected.quality
    assert response.success, response.message
    assert response.force_closure == q.force_closure
    assert response.epsilon == pytest.approx(q.epsilon, rel=1e-9, abs=1e-12)
    assert response.volume == pytest.approx(q.volume, rel=1e-9, abs=1e-15)


def _check_log(proc, start_line=0):
    lines = proc.output().splitlines()[start_line:]
    long = [(len(line), line[:120]) for line in lines if len(line) > LOG_LINE_BOUND]
    assert not long, long
    assert "Traceback" not in "\n".join(lines)
    return lines


def test_request_burst_is_answered_bounded_and_memory_returns(fuzzed, ros, expected):
    proc, client = fuzzed
    pid = proc.popen.pid
    for _ in range(3):  # warm-up: the models and the first evaluation's allocations
        _check_valid(ros.call(client, corpus.valid_request()), expected)
    base = settled_rss_kb(pid, quiet=0.3)
    log_start = len(proc.output().splitlines())

    pending = []
    for case in corpus.service_cases():  # the whole corpus in flight at once
        pending.append((case, client.call_async(case.make())))
        pending.append((None, client.call_async(corpus.valid_request())))
    futures = [f for _, f in pending]
    ros.spin_until(lambda: all(f.done() for f in futures), timeout=45)
    missing = [case.name if case else "valid" for case, f in pending if not f.done()]
    assert not missing, f"{len(missing)} of {len(pending)} requests unanswered: {missing}"
    for case, future in pending:
        response = future.result()
        if case is None:
            _check_valid(response, expected)
            continue
        assert not response.success, case.name
        assert case.word in response.message, (case.name, response.message[:300])
        assert len(response.message) <= ANSWER_BOUND, (case.name, len(response.message))
        assert "internal error" not in response.message, (case.name, response.message[:300])
    pending.clear()

    after = settled_rss_kb(pid)
    assert after <= 1.10 * base, f"RSS {base} kB before the burst, {after} kB after"
    _check_log(proc, log_start)
    assert proc.alive
    _check_valid(ros.call(client, corpus.valid_request()), expected)


def test_topic_burst_warns_once_per_message_bounded_and_recovers(fuzzed, ros):
    proc, client = fuzzed
    pid = proc.popen.pid
    pose_pub = ros.publisher(corpus.PoseStamped, proc.name_of("hand_pose"), qos=1)
    joints_pub = ros.publisher(corpus.JointState, proc.name_of("joint_states"), qos=1)
    quality = ros.subscribe(GraspQuality, proc.name_of("grasp_quality"))
    ros.wait_for_subscribers(pose_pub)
    ros.wait_for_subscribers(joints_pub)
    ros.spin_until(lambda: ros.node.count_publishers(proc.name_of("grasp_quality")), 10)

    stamps = iter(range(1, 10**6))

    def send_good(resend=False):
        """A good pair, and its answer awaited; with `resend` (the first pair only: it proves
        the connections) a lost pair is sent again with a new stamp, and the last one's answer
        is awaited. After a bad case it is sent once: a good pair the node ignores fails."""
        sent = []

        def send(attempt):
            sent.append((next(stamps), 0))
            pose_pub.publish(corpus.pose_msg(stamp=sent[-1]))
            joints_pub.publish(corpus.joints_msg(stamp=sent[-1]))

        def answered():
            return any((q.header.stamp.sec, q.header.stamp.nanosec) == sent[-1] for q in quality)

        if resend:
            ok = ros.send_until(send, answered, 30)
        else:
            send(0)
            ok = ros.spin_until(answered, 10)
        assert ok, proc.output()[-2000:]
        assert quality[-1].force_closure

    send_good(resend=True)
    base = settled_rss_kb(pid, quiet=0.3)
    for case in corpus.topic_cases():
        log_start = len(proc.output().splitlines())
        pose, joints = case.make()
        s = (next(stamps), 0)
        for msg in (pose, joints):
            if msg is not None:
                msg.header.stamp.sec, msg.header.stamp.nanosec = s
        if joints is not None:
            joints_pub.publish(joints)
        if pose is not None:
            pose_pub.publish(pose)

        def warned(log_start=log_start, word=case.word):
            return [
                line
                for line in proc.output().splitlines()[log_start:]
                if "WARN" in line and word in line
            ]

        assert ros.spin_until(warned, 15), (case.name, proc.output()[-1500:])
        assert all(len(line) <= LOG_LINE_BOUND for line in warned()), case.name
        send_good()  # the topic path still evaluates good input, and the next case warns anew
    after = settled_rss_kb(pid)
    assert after <= 1.10 * base, f"RSS {base} kB before the burst, {after} kB after"
    _check_log(proc)
    assert proc.alive
