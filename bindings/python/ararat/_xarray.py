"""Result -> xarray.Dataset (and NetCDF): the layout of docs/python.md#xarray."""
from __future__ import annotations

import json
import os
from typing import Any, Dict

import numpy as np

_LONG = {
    "brf": "bidirectional reflectance factor",
    "hdrf": "hemispherical-directional reflectance factor",
    "albedo": "directional-hemispherical reflectance (albedo)",
    "radiance": "mean radiance of the image",
}
_PART_LONG = {
    "unscattered": "part from sky light that reached the sensor without scattering (order 0)",
    "single_uncollided": "part from light scattered once, by the ground (single uncollided)",
    "single_collided": "part from light scattered once, by anything but the ground (single collided)",
    "multiple": "part from light scattered two or more times",
}


def _import_xarray():
    try:
        import xarray as xr
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("Result.to_xarray needs xarray (and netCDF4 for to_netcdf): "
                          "pip install 'ararat[xarray]'") from e
    return xr


def to_dataset(res) -> Any:
    xr = _import_xarray()
    doc: Dict[str, Any] = res.to_dict()
    sensor, quantity = doc["sensor"], doc["quantity"]
    main = {"perspective": "radiance", "albedo": "albedo"}.get(sensor, "brf")
    if sensor == "perspective":
        units: Dict[str, str] = {"units": "sr-1", "comment": "radiance in the units of sun.irradiance per steradian"}
        std = None
    else:
        units = {"units": "1"}
        std = "surface_bidirectional_reflectance" if quantity == "brf" else None
    native = res._native
    value = native.value
    nv, nb = value.shape
    sun = doc["job"]["sun"]

    def attrs(long_name: str, standard_name: Any = None, **extra: str) -> Dict[str, str]:
        a = {"long_name": long_name, **units, **extra}
        if standard_name:
            a["standard_name"] = standard_name
        return a

    what = _LONG[quantity]
    data: Dict[str, Any] = {
        main: (("view", "w"), value, attrs(what, std, ancillary_variables=f"{main}_stderr", quantity=quantity)),
        f"{main}_stderr": (("view", "w"), native.stderr,
                           attrs(f"standard error of the {what}", f"{std} standard_error" if std else None)),
    }
    for p in ("unscattered", "single_uncollided", "single_collided", "multiple"):
        data[p] = (("view", "w"), getattr(native, p), attrs(f"{_PART_LONG[p]} of {main}",
                                                            ancillary_variables=f"{p}_stderr"))
        data[f"{p}_stderr"] = (("view", "w"), getattr(native, p + "_stderr"),
                               attrs(f"standard error of {p}"))
    data["by_order"] = (("view", "order", "w"), native.by_order,
                        attrs(f"part of {main} from light scattered exactly `order` times",
                              ancillary_variables="by_order_stderr"))
    data["by_order_stderr"] = (("view", "order", "w"), native.by_order_stderr, attrs("standard error of by_order"))
    data["rays"] = (("view",), native.rays, {"long_name": "camera paths traced", "units": "1"})
    data["e_total"] = (("w",), native.e_total, {
        "long_name": "irradiance of a horizontal plane (the normalisation of brf, hdrf and albedo)",
        "comment": "in the units of sun.irradiance"})
    coords: Dict[str, Any] = {
        "w": ("w", native.bands_nm, {"units": "nm", "standard_name": "radiation_wavelength",
                                     "long_name": "wavelength of the band"}),
        "band": ("w", np.asarray(doc["band_names"], dtype=object), {"long_name": "band name"}),
        "vza": ("view", native.view_zenith_deg, {"units": "degree", "standard_name": "sensor_zenith_angle",
                                                "long_name": "view zenith angle"}),
        "vaa": ("view", native.view_azimuth_deg, {
            "units": "degree", "standard_name": "sensor_azimuth_angle",
            "long_name": "view azimuth angle: of the sensor's position, clockwise from north"}),
        "sza": ((), float(sun["zenith_deg"]), {"units": "degree", "standard_name": "solar_zenith_angle",
                                               "long_name": "sun zenith angle"}),
        "saa": ((), float(sun["azimuth_deg"]), {
            "units": "degree", "standard_name": "solar_azimuth_angle",
            "long_name": "sun azimuth angle: of the sun's position, clockwise from north"}),
        "order": ("order", np.arange(1, native.by_order.shape[1] + 1), {"long_name": "scattering order"}),
    }
    geo = doc["geometry"]
    if native.image is not None:  # perspective: row 0 is the top of the picture
        h, w = native.image.shape[:2]
        coords["row"] = ("row", np.arange(h), {"long_name": "image row (0: top)"})
        coords["col"] = ("col", np.arange(w), {"long_name": "image column (0: left)"})
        data["image"] = (("row", "col", "w"), native.image, attrs("radiance per pixel"))
        data["image_stderr"] = (("row", "col", "w"), native.image_stderr, attrs("standard error of image"))
    maps = native.view_images
    if maps:  # brf maps over the target: column 0 west, row 0 north
        h, w = maps[0].shape[:2]
        x0, y0, x1, y1 = geo["target"]
        coords["x"] = ("x", x0 + (np.arange(w) + 0.5) * (x1 - x0) / w,
                       {"units": "m", "long_name": "x (east) of the cell centre", "axis": "X"})
        coords["y"] = ("y", y1 - (np.arange(h) + 0.5) * (y1 - y0) / h,
                       {"units": "m", "long_name": "y (north) of the cell centre", "axis": "Y"})
        data[f"{main}_map"] = (("view", "y", "x", "w"), np.stack(maps), attrs(f"{what} per cell of the target"))
        data[f"{main}_map_stderr"] = (("view", "y", "x", "w"), np.stack(native.view_images_stderr),
                                      attrs(f"standard error of {main}_map"))
    prov = doc["provenance"]
    gattrs: Dict[str, Any] = {
        "Conventions": "CF-1.8",
        "title": f"libararat {sensor} sensor result ({quantity})",
        "source": f"libararat {doc['ararat_version']} (commit {prov['commit'] or 'unknown'})",
        "history": f"{prov['date_utc']}: {prov['command_line']}".strip(),
        "ararat_version": doc["ararat_version"],
        "sensor": sensor,
        "quantity": quantity,
        "geometry_periodic": int(bool(geo["periodic"])),
        "geometry_tile": np.asarray(geo["tile"], dtype=float),
        "geometry_reference_z": float(geo["reference_z"]),
        "geometry_ground": "; ".join(geo["ground"]),
        "warnings": "\n".join(doc["warnings"]),
        "job": json.dumps(doc["job"], sort_keys=True),
    }
    if "target" in geo:
        gattrs["geometry_target"] = np.asarray(geo["target"], dtype=float)
    for k, v in prov.items():
        gattrs[f"provenance_{k}"] = v if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)
    return xr.Dataset(data_vars=data, coords=coords, attrs=gattrs)


def write_netcdf(ds, path: str, **kwargs: Any) -> str:
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = os.path.join(folder, f".{os.path.basename(path)}.tmp{os.getpid()}")
    try:
        ds.to_netcdf(tmp, **kwargs)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    return path
