"""Writers: Parquet datasets and Rerun recordings of crossings."""
from .rerun import write_recording  # noqa: F401  (rerun-sdk itself is imported on first use)
