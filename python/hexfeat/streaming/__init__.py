"""Online classification: samples in, one result per window out, equal to the offline
path window for window, over one Rust engine.

- :mod:`~hexfeat.streaming.stream`: ``StreamingClassifier`` (``MultiChannelStreamingClassifier``
  is the same class): servo rows ``push(t, goal, actual)``, or named sensors at their
  own rates ``push(sensor, t, data)`` for any feature-set model;
- :mod:`~hexfeat.streaming.servo`: the servo form and ``StreamResult``;
- :mod:`~hexfeat.streaming.channels`: the named-sensor form.
"""

from hexfeat.streaming.servo import StreamResult
from hexfeat.streaming.stream import MultiChannelStreamingClassifier, StreamingClassifier

__all__ = ["MultiChannelStreamingClassifier", "StreamResult", "StreamingClassifier"]
