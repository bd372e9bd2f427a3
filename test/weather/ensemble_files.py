"""Ensemble forecast files written HERE (eccodes / xarray), in the layouts the centres use, for the ensemble
tests (issue 21). Not the product's writer: evtol_wind_planner.weather.synthetic writes no ensembles.

GRIB2 (regular lat/lon, rows north -> south, isobaric levels with u/v/gh per member, a forecast from one
base time with steps of 3 h, as the centres distribute them):

* ``ecmwf``: ECMWF ENS - centre 98 (ecmf), product definition template 1 "individual ensemble forecast",
  typeOfGeneratingProcess 4 (ensemble forecast), typeOfProcessedData 3 (control forecast) for the control
  and 4 (perturbed forecast) for the others, perturbationNumber 0 = the control, numberOfForecastsInEnsemble
  51 (50 perturbed + the control).
* ``gefs``: NCEP GEFS - centre 7 (kwbc), template 1, typeOfGeneratingProcess 4, typeOfEnsembleForecast 1
  (unperturbed control, ``gec00``) or 3 (positively perturbed, ``gepNN``), perturbationNumber,
  numberOfForecastsInEnsemble 31.

``write_grib_ensemble(..., per_member=True)`` writes one file per member (``gec00.grib2``,
``gep01.grib2``, ...), as GEFS and the ECMWF open data distribute them.
"""

from __future__ import annotations

import calendar
import os

import numpy as np

LAYOUTS = {
    "ecmwf": {"centre": 98, "size": 51},
    "gefs": {"centre": 7, "size": 31},
}


def _ymd_hm(t_s: float) -> tuple[int, int]:
    import time

    g = time.gmtime(t_s)
    return g.tm_year * 10000 + g.tm_mon * 100 + g.tm_mday, g.tm_hour * 100 + g.tm_min


def utc(y, mo, d, h=0) -> float:
    return float(calendar.timegm((y, mo, d, h, 0, 0)))


def write_grib_ensemble(path, lat_deg, lon_deg, base_s, steps_h, levels_hPa, members: dict, layout="gefs",
                        per_member=False, bits=24) -> list[str]:
    """``members``: member number -> dict(u=, v=, gh=) arrays (step, level, lat, lon) on ascending
    ``lat_deg``/``lon_deg``; the file writes rows north -> south. Returns the paths written."""
    import eccodes as ec

    spec = LAYOUTS[layout]
    lat, lon = np.asarray(lat_deg, float), np.asarray(lon_deg, float)
    tmpl = ec.codes_grib_new_from_samples("GRIB2")
    paths, opened = [], {}
    try:
        ec.codes_set(tmpl, "centre", spec["centre"])
        ec.codes_set(tmpl, "shapeOfTheEarth", 6)
        for k, val in dict(Ni=lon.size, Nj=lat.size, latitudeOfFirstGridPointInDegrees=float(lat[-1]),
                           longitudeOfFirstGridPointInDegrees=float(lon[0]) % 360.0,
                           latitudeOfLastGridPointInDegrees=float(lat[0]),
                           longitudeOfLastGridPointInDegrees=float(lon[-1]) % 360.0,
                           iDirectionIncrementInDegrees=float(lon[1] - lon[0]),
                           jDirectionIncrementInDegrees=float(lat[1] - lat[0])).items():
            ec.codes_set(tmpl, k, val)
        ec.codes_set(tmpl, "jScansPositively", 0)
        ec.codes_set(tmpl, "productDefinitionTemplateNumber", 1)
        ec.codes_set(tmpl, "typeOfGeneratingProcess", 4)
        ec.codes_set(tmpl, "numberOfForecastsInEnsemble", spec["size"])
        ec.codes_set(tmpl, "typeOfFirstFixedSurface", 100)
        ec.codes_set(tmpl, "scaleFactorOfFirstFixedSurface", 0)
        ec.codes_set(tmpl, "indicatorOfUnitOfTimeRange", 1)        # hours
        ec.codes_set(tmpl, "packingType", "grid_simple")
        ec.codes_set(tmpl, "bitsPerValue", bits)
        date, hhmm = _ymd_hm(base_s)
        ec.codes_set(tmpl, "dataDate", date)
        ec.codes_set(tmpl, "dataTime", hhmm)
        for number, f in members.items():
            name = (f"gec{number:02d}" if number == 0 else f"gep{number:02d}") + ".grib2"
            out = os.path.join(path, name) if per_member else os.fspath(path)
            if out not in opened:
                opened[out] = open(out, "wb")
                paths.append(out)
            fh = opened[out]
            for it, step in enumerate(steps_h):
                for il, p in enumerate(levels_hPa):
                    for (cat, num), key in (((2, 2), "u"), ((2, 3), "v"), ((3, 5), "gh")):
                        if key not in f:
                            continue
                        h = ec.codes_clone(tmpl)
                        if layout == "ecmwf":
                            ec.codes_set(h, "typeOfProcessedData", 3 if number == 0 else 4)
                        else:
                            ec.codes_set(h, "typeOfEnsembleForecast", 1 if number == 0 else 3)
                        ec.codes_set(h, "perturbationNumber", int(number))
                        ec.codes_set(h, "forecastTime", int(step))
                        ec.codes_set(h, "parameterCategory", cat)
                        ec.codes_set(h, "parameterNumber", num)
                        ec.codes_set(h, "scaledValueOfFirstFixedSurface", int(round(p * 100)))
                        ec.codes_set_values(h, np.ascontiguousarray(f[key][it, il][::-1]).ravel())
                        ec.codes_write(h, fh)
                        ec.codes_release(h)
    finally:
        for fh in opened.values():
            fh.close()
        ec.codes_release(tmpl)
    return paths


def isa_height_m(p_hPa):
    """ICAO standard atmosphere height (m) of a pressure (troposphere), for plausible gh values."""
    return 44330.77 * (1.0 - (np.asarray(p_hPa, float) / 1013.25) ** 0.190263)


def decode_with_eccodes(paths, short):
    """{(number, validity epoch s, level hPa): values (lat ascending, lon ascending)} of every ``short``
    message, decoded with eccodes directly (independent of the readers)."""
    import eccodes as ec

    out = {}
    for p in paths:
        with open(p, "rb") as fh:
            while (h := ec.codes_grib_new_from_file(fh)) is not None:
                try:
                    if ec.codes_get(h, "shortName") != short:
                        continue
                    d, t = ec.codes_get(h, "validityDate"), ec.codes_get(h, "validityTime")
                    ts = utc(d // 10000, d // 100 % 100, d % 100, t // 100)
                    ni, nj = ec.codes_get(h, "Ni"), ec.codes_get(h, "Nj")
                    vals = ec.codes_get_values(h).reshape(nj, ni)
                    if not ec.codes_get(h, "jScansPositively"):
                        vals = vals[::-1]
                    out[(ec.codes_get(h, "number"), ts, float(ec.codes_get(h, "level")))] = vals
                finally:
                    ec.codes_release(h)
    return out
