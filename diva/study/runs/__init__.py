"""The run layer: every run of the study one row of one SQLite store.

- `jobs`: the friction sweep's jobs and their configuration hashes;
- `store`: the store (`ResultStore`), and the one place a database is checked;
- `backends`: local worker processes or Ray tasks;
- `sweep`: `run_sweep`, the resumable driver (runs what the store lacks, one row each);
- `report`: Fig. 2 and its tables from the store;
- `reproduce`: every experiment of `diva.study.experiments` (or one) through one store,
  then their pages.

None of them imports the CLI (`diva.cli` is built on them).
"""
