"""Reading and writing robot logs.

- :mod:`~hexfeat.io.recording`: the servo recording CSV format (``Recording``,
  ``read_recording``, ``write_recording``, datasets of recordings);
- :mod:`~hexfeat.io.rosbag`: ROS 1 / ROS 2 bags and MCAP files without ROS (the ``ros``
  extra; imported on use).

Multi-channel sensor CSVs are read by :func:`hexfeat.features.channels.read_sensor_csv`,
BorealTC folders by :func:`hexfeat.evaluation.borealtc.read_borealtc`.
"""

from hexfeat.io.recording import (
    Recording,
    read_dataset,
    read_recording,
    write_dataset,
    write_recording,
)

__all__ = ["Recording", "read_dataset", "read_recording", "write_dataset", "write_recording"]
