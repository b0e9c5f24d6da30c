"""Shared infrastructure: storage locations, locks, jobs and executors, configuration
serialisation, provenance and the machine description. Imports nothing of ours."""
