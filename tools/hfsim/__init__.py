"""holdfast closed-loop simulation tools: run a scenario (run), compute its statistics (stats),
write the report (report). The statistics are defined in docs/statistics.md, the run summary
in docs/run-summary.md; `tools/sim` is the command-line entry point."""
