"""grasp_quality_node.clients against a real rclpy service: a request whose answer does not come
within `resend_after` is sent again and the first answer that arrives is taken; no answer at all
gives None at the timeout."""

import threading
import time

import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor

from grasp_quality_msgs.srv import EvaluateGrasp
from grasp_quality_node.clients import SettledServices, call_service


def _server(name, delays):
    """A node serving EvaluateGrasp at `name` in its own executor thread: the k-th request is
    answered after delays[k] s (None: never answered in time), with message 'answer k'."""
    node = rclpy.create_node(f"slow_server_{abs(hash(name)) % 10**6}")
    count = {"n": 0}
    lock = threading.Lock()
    stop = threading.Event()  # set at teardown: the unanswered requests return

    def serve(request, response):
        with lock:
            k = count["n"]
            count["n"] += 1
        delay = delays[k] if k < len(delays) else 0.0
        stop.wait(60.0 if delay is None else delay)
        response.message = f"answer {k}"
        return response

    node.create_service(EvaluateGrasp, name, serve, callback_group=ReentrantCallbackGroup())
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    return node, executor, count, stop


def _close(node, executor, stop):
    stop.set()
    time.sleep(0.2)  # the woken callbacks answer and end
    executor.shutdown(timeout_sec=1.0)
    node.destroy_node()


def test_a_slow_answer_is_overtaken_by_the_resent_request(ros):
    node, executor, count, stop = _server("/clients_test/slow", [None, 0.0])
    try:
        client = ros.wait_for_service(EvaluateGrasp, "/clients_test/slow")
        t = time.monotonic()
        answer = call_service(
            client, EvaluateGrasp.Request(), 20.0, ros._spin_once, resend_after=1.0
        )
        took = time.monotonic() - t
        assert answer is not None and answer.message == "answer 1"
        assert count["n"] == 2  # sent twice
        assert 1.0 <= took < 15.0
    finally:
        _close(node, executor, stop)


def test_no_answer_at_all_is_none_at_the_timeout(ros):
    node, executor, count, stop = _server("/clients_test/mute", [None] * 10)
    try:
        client = ros.wait_for_service(EvaluateGrasp, "/clients_test/mute")
        t = time.monotonic()
        answer = call_service(
            client, EvaluateGrasp.Request(), 2.5, ros._spin_once, resend_after=1.0
        )
        assert answer is None
        assert 2.5 <= time.monotonic() - t < 5.0
        assert count["n"] == 3  # sent at 0, 1 and 2 s
    finally:
        _close(node, executor, stop)


def test_settled_names_a_service_only_after_it_has_been_ready_a_while(ros):
    client = ros.node.create_client(EvaluateGrasp, "/clients_test/settle")
    settled = SettledServices(0.5)
    clients = {"s": client}
    assert settled(clients) == set()  # no server yet
    node, executor, _, stop = _server("/clients_test/settle", [])
    try:
        assert ros.spin_until(client.service_is_ready, 10)
        seen = time.monotonic()
        assert settled(clients, seen) == set()  # just discovered
        assert settled(clients, seen + 0.4) == set()
        assert settled(clients, seen + 0.5) == {"s"}
        assert SettledServices(0.5)(clients, seen + 0.5) == set()  # another tracker starts anew
    finally:
        _close(node, executor, stop)
    assert ros.spin_until(lambda: not client.service_is_ready(), 10)
    assert settled(clients) == set()
    ros.node.destroy_client(client)
