from setuptools import find_packages, setup

package_name = "roleswitch_robot"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["config/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", ["roleswitch_robot/config/palette.yaml",
                                                 "roleswitch_robot/config/robot.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="roleswitch developers",
    maintainer_email="roleswitch@example.com",
    description="Triggers, Q-learner, motor schemas, role FSAs, barcode vision and their ROS 2 nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "msg_echo = roleswitch_robot.nodes.msg_echo:main",
            "blob_detector = roleswitch_robot.nodes.blob_detector:main",
            "trigger_node = roleswitch_robot.nodes.trigger_node:main",
            "role_selector = roleswitch_robot.nodes.role_selector:main",
            "behaviour = roleswitch_robot.nodes.behaviour:main",
            "robot_stack = roleswitch_robot.nodes.robot_stack:main",
            "palette_calibrate = roleswitch_robot.vision.calibrate:main",
        ],
    },
)
