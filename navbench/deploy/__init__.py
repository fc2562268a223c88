"""From benchmark to robot: a policy exported as a stand-alone ONNX or TorchScript model
(:mod:`~navbench.deploy.export`), and a laser scan turned into the observation it reads
(:mod:`~navbench.deploy.scan`, with the layout of :mod:`~navbench.deploy.layout`)."""

from navbench.deploy.export import ExportError, ExportResult, export_metadata, export_policy
from navbench.deploy.layout import ObservationLayout, observation_layout
from navbench.deploy.scan import scan_observation

__all__ = [
    "ExportError",
    "ExportResult",
    "ObservationLayout",
    "export_metadata",
    "export_policy",
    "observation_layout",
    "scan_observation",
]
