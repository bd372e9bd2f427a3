import pytest

from evtol_wind_planner.weather import synthetic


@pytest.fixture(scope="session")
def syn():
    """The default synthetic RAP-like field (NY-like plane, Lambert grid, 5 epochs, strongest index 3)."""
    return synthetic.make_synthetic()


@pytest.fixture(scope="session")
def files(syn, tmp_path_factory):
    d = tmp_path_factory.mktemp("wx")
    return {"grib": synthetic.write_grib(d / "rap.grib2", syn),
            "nc": synthetic.write_netcdf(d / "rap.nc", syn),
            "latlon": synthetic.write_netcdf(d / "latlon.nc", syn, grid="latlon"),
            "grib-latlon": synthetic.write_grib(d / "latlon.grib2", syn, grid="latlon")}
