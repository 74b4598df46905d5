from setuptools import find_packages, setup

package_name = "arm_bringup"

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
    description="Assembly of the pilot-arm pipeline: the stage description, batch and live runs, "
                "log import, studies, reports and the `arm` CLI.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "arm = arm_bringup.cli.main:main",
        ],
        # the player plays collective-lever logs directly (arm_rostools.play.source.load_source)
        "arm_rostools.play_sources": ["csv = arm_bringup.inputs:load_csv_play_source",
                                      "mat = arm_bringup.inputs:load_log_play_source"],
    },
)
