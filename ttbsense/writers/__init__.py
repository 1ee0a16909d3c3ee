"""Writers: Parquet datasets and Rerun recordings of crossings."""
