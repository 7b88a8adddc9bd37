"""Virtual-sensor logs as labelled Dataset variables (a ``sensor`` dimension), added to a result.

The records are computed by :func:`drillvib.model.sensors.sensor_series` from
the run's sampled states ``q``, ``qdot`` (and the accelerations of the
right-hand side at those samples): nothing is re-simulated.  This module only
labels them: per-sensor variables ``sensor_*`` on ``(time, sensor)``, the
downhole series ``downhole_*`` on ``(time,)``, and the coordinates
``sensor`` (the names), ``sensor_distance`` [m], ``sensor_radius`` [m],
``sensor_angle`` [rad].  Conventions (frames, signs, gravity) are those of
:mod:`drillvib.physics.accelerometer`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr

from drillvib.model.assembly import Model, assemble
from drillvib.model.sensors import DOWNHOLE, PER_SENSOR, Sensor, configured_sensors, sensor_series
from drillvib.physics.accelerometer import STANDARD_GRAVITY
from drillvib.results.dataset import config_of

__all__ = ["add_sensors", "with_configured_sensors", "sensors", "sensor_dataset", "states_of"]


def states_of(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """``(t [s], Y = [q, qdot])`` of a result Dataset: the sampled states, (n,) and (n, 2 nq)."""
    return ds["time"].values, np.concatenate([ds["q"].values, ds["qdot"].values], axis=1)


def sensor_dataset(model: Model, ds: xr.Dataset, sensors: Sequence[Sensor]) -> xr.Dataset:
    """The sensor logs of the run ``ds`` of ``model`` as a Dataset on ``ds``'s ``time`` (module docstring)."""
    t, Y = states_of(ds)
    if Y.shape[1] != 2 * model.layout.nq:
        raise ValueError(f"sensors: the result has {Y.shape[1] // 2} coordinates, the model {model.layout.nq}")
    names, per, down = sensor_series(model, t, Y, sensors)
    out = xr.Dataset(
        {k: (("time", "sensor"), v) for k, v in per.items()} | {k: (("time",), v) for k, v in down.items()},
        coords={
            "time": ds["time"],
            "sensor": ("sensor", np.array(names, dtype=object)),
            "sensor_distance": (
                "sensor",
                [sn.distance_from_bit for sn in sensors],
                {"units": "m", "long_name": "sensor distance above the bit"},
            ),
            "sensor_radius": (
                "sensor",
                [sn.radius for sn in sensors],
                {"units": "m", "long_name": "sensor radius in the collar"},
            ),
            "sensor_angle": (
                "sensor",
                [sn.angle for sn in sensors],
                {"units": "rad", "long_name": "sensor angle from the collar's reference line"},
            ),
        },
    )
    for k, (u, ln) in (PER_SENSOR | DOWNHOLE).items():
        out[k].attrs.update(units=u, long_name=ln)
    out.attrs["standard_gravity"] = STANDARD_GRAVITY
    return out


def add_sensors(ds: xr.Dataset, sensors: Sequence[Sensor], model: Model | None = None) -> xr.Dataset:
    """``ds`` with the sensor logs of ``sensors`` added (a new Dataset; ``ds`` is not changed).

    ``model`` defaults to the model assembled from the run's configuration
    (:func:`~drillvib.results.dataset.config_of`).  Sensor variables already in
    ``ds`` are replaced.
    """
    model = assemble(config_of(ds)) if model is None else model
    old = [k for k in ds.variables if k.startswith(("sensor_", "downhole_")) or k == "sensor"]
    return xr.merge([ds.drop_vars(old), sensor_dataset(model, ds, sensors)], combine_attrs="override")


def with_configured_sensors(ds: xr.Dataset, model: Model) -> xr.Dataset:
    """``ds`` with the logs of the configuration's sensors (``sensors.positions``), if it has any.

    :func:`add_sensors` on the run's own states; a sensor beyond the lateral
    model is an error of the configuration (ValueError, one line).
    """
    found = configured_sensors(model.config)
    return add_sensors(ds, found, model) if found else ds


def sensors(ds_or_model_and_ds, sensors: Sequence[Sensor]) -> xr.Dataset:
    """A run's result with virtual-sensor logs: ``drillvib.sensors(ds, [Sensor(13.7, 0.05, name="mwd")])``.

    Parameters
    ----------
    ds_or_model_and_ds : xarray.Dataset or (Model, xarray.Dataset)
        A result of :func:`drillvib.simulate` (its model is assembled again
        from its configuration), or the model and the result together.
    sensors : sequence of :class:`~drillvib.model.sensors.Sensor`

    Returns
    -------
    xarray.Dataset
        The result with the ``sensor_*`` and ``downhole_*`` variables added.
    """
    if isinstance(ds_or_model_and_ds, xr.Dataset):
        return add_sensors(ds_or_model_and_ds, sensors)
    model, ds = ds_or_model_and_ds
    return add_sensors(ds, sensors, model)
