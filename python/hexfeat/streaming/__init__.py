"""Online classification: samples in, one result per window out, equal to the offline
path window for window.

- :mod:`~hexfeat.streaming.servo`: ``StreamingClassifier`` over servo goal/actual
  chunks (the Rust engine), ``StreamResult``;
- :mod:`~hexfeat.streaming.channels`: ``MultiChannelStreamingClassifier`` over named
  sensors at their own rates, for any feature-set model.
"""

from hexfeat.streaming.channels import MultiChannelStreamingClassifier
from hexfeat.streaming.servo import StreamingClassifier, StreamResult

__all__ = ["MultiChannelStreamingClassifier", "StreamResult", "StreamingClassifier"]
