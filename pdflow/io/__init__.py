"""Reading and writing a run's files: fields (parallel HDF5 + XDMF), history and summary,
checkpoints; ``run_output`` reads a finished run's folder back."""

from pdflow.io.run_output import RunOutput, read_history, read_run, read_scene, read_summary

__all__ = ["RunOutput", "read_history", "read_run", "read_scene", "read_summary"]
