"""Publishers for the in-process seam tests (test_node_seams.py, test_in_flight_seams.py): a real publisher
that also keeps every message it sent, under the test's condition variable."""

import threading


class Kept:
    """Publishes through ``pub`` and keeps each message in ``msgs``, notifying ``cv``."""

    def __init__(self, pub, cv):
        self.pub, self.cv, self.msgs = pub, cv, []

    def publish(self, msg):
        with self.cv:
            self.msgs.append(msg)
            self.cv.notify_all()
        self.pub.publish(msg)


def recording_outputs():
    """(condition, {topic: Kept}, the node's ``outputs`` factory that fills it): every publisher the node makes
    kept under one condition variable."""
    cv, kept = threading.Condition(), {}

    def record(topic, pub):
        kept[topic] = Kept(pub, cv)
        return kept[topic]
    return cv, kept, record
