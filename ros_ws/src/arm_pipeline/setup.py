from setuptools import find_packages, setup

package_name = "arm_pipeline"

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
    maintainer="Pilot arm impedance maintainers",
    maintainer_email="maintainers@pilot-arm-impedance.invalid",
    description="Contracts of the pilot-arm pipeline: topic names, QoS, message codecs, "
                "diagnostics and markers, the stage protocol and the stage node base.",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
