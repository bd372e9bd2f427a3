"""evtol_wind_planner: wind-optimal cruise trajectories for a multirotor eVTOL (ament_python package)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "evtol_wind_planner"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*", "msg_adapters", "msg_adapters.*"])
    + [f"{PACKAGE}._config"],
    # config/ ships twice: as package data (pip installs: the CLI and nodes work from any directory) and
    # under share/ (colcon installs, found through ament_index)
    package_dir={f"{PACKAGE}._config": "config"},
    package_data={f"{PACKAGE}._config": ["*.yaml", "studies/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/config/studies", glob("config/studies/*.yaml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
    ],
    python_requires=">=3.10",
    install_requires=[
        "casadi>=3.6.5,<3.9",
        "numpy>=1.26,<3",
        "scipy>=1.12,<2",
        "pyyaml>=6,<7",
        "ros-jazzy-rclpy>=7.1,<8",
        "ros-jazzy-common-interfaces>=5.3,<6",
        "ros-jazzy-rmw-fastrtps-cpp>=8.4,<9",
        # weather data and studies (issue: studies)
        "xarray>=2024.1",
        "netCDF4>=1.6,<2",
        "cfgrib>=0.9.14,<0.10",
        "eccodes>=2.37,<3",
        "pyproj>=3.7,<3.8",
        "dask[distributed]>=2024.1",
        "tqdm>=4.66,<5",
        "matplotlib>=3.8,<4",
        # keep-out zones (issue 12): geometry and, with pyproj above, the local metric projection
        "shapely>=2.2,<2.3",
    ],
    extras_require={
        "test": ["pytest>=8,<10", "hypothesis>=6.100,<7", "pytest-timeout>=2.3,<3", "ruff>=0.6"],
    },
    zip_safe=False,
    maintainer="evtol_wind_planner developers",
    maintainer_email="evtol-wind-planner@example.invalid",
    description="Energy-optimal (wind-optimal) cruise planning for a multirotor eVTOL, with ROS 2 nodes",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "evtol-wind-planner = evtol_wind_planner.cli:main",
            # the nodes start in nodes/entry.py: SIGINT/SIGTERM are caught before the heavy imports
            "planner_node = evtol_wind_planner.nodes.entry:planner_node",
            "great_circle_node = evtol_wind_planner.nodes.entry:great_circle_node",
            "wind_field_node = evtol_wind_planner.nodes.entry:wind_field_node",
        ],
    },
)
