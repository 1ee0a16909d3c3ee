"""ttbsense: train–track–bridge interaction crossings turned into labelled sensor data."""

__version__ = "0.1.0"
