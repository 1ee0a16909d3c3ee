"""Writers: Parquet datasets (`parquet`), Rerun recordings (`rerun`) and the entity paths both
name (`entities`)."""
