from setuptools import find_packages, setup

package_name = "arm_dynamics"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    entry_points={"console_scripts": ["dynamics_node = arm_dynamics.node:main"]},
    maintainer="Pilot arm impedance maintainers",
    maintainer_email="maintainers@pilot-arm-impedance.invalid",
    description="Inverse dynamics, muscle activation and validation studies of the pilot's arm.",
    license="Apache-2.0",
)
