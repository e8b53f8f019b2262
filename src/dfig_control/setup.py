"""colcon (ament_python) build of the dfig_control package, for use inside a ROS 2 workspace.

The repository's top-level pyproject.toml installs all three packages with pip; this file lets
`colcon build` treat src/dfig_control as an ament_python package (the package root is this folder).
"""

from setuptools import find_packages, setup

setup(
    name="dfig_control",
    version="0.1.0",
    packages=["dfig_control"] + ["dfig_control." + p for p in find_packages(".")],
    package_dir={"dfig_control": "."},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/dfig_control"]),
        ("share/dfig_control", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    license="Apache-2.0",
)
