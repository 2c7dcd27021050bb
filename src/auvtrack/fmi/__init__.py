"""FMI 2.0 co-simulation units (``auvtrack export-fmu``): the exported controller and the vehicle as FMUs.

* :func:`export_fmu`: the controller FMU (the ``export-c`` C99 behind the FMI API, no Python inside) and the
  vehicle FMU (the paper's 5-DOF model with its actuators), compiled with the system C compiler and zipped;
* :mod:`auvtrack.fmi.cosim`: closed loops of the two FMUs in fmpy (a master of our own, in the kernel's order or
  in libcosim's) and in DNV's libcosim (``libcosimpy``), to compare with the kernel's run;
* the pieces: :mod:`~auvtrack.fmi.variables`, :mod:`~auvtrack.fmi.model_description`, :mod:`~auvtrack.fmi.glue`,
  :mod:`~auvtrack.fmi.controller_unit`, :mod:`~auvtrack.fmi.vehicle_unit`, :mod:`~auvtrack.fmi.build`.
"""

from __future__ import annotations

from auvtrack.fmi.export import FMUExport, export_fmu

__all__ = ["FMUExport", "export_fmu"]
