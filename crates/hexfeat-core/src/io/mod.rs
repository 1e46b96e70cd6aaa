//! Recordings from files, with no Python: sensors of named channels
//! ([`sensor_csv`]: the sensor CSVs of `hexfeat.features.channels.read_sensor_csv`, one
//! sensor per file; a servo recording CSV's `goal` and `actual` columns as two sensors).

pub mod sensor_csv;

pub use sensor_csv::{read_sensor_csv, servo_csv_sensors, ChannelRecording, Sensor};
