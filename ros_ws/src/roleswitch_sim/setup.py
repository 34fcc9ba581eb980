from setuptools import find_packages, setup

package_name = "roleswitch_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["maps/*.yaml", "world/camera_sensor.yaml", "experiments/provenance/version_aliases.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", ["config/roleswitch.rviz", "config/foxglove_layout.json"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="roleswitch developers",
    maintainer_email="roleswitch@example.com",
    description="The roleswitch world, fast batch engine, training and paper experiments.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim_info = roleswitch_sim.nodes.sim_info:main",
            "world_sim = roleswitch_sim.nodes.world_sim:main",
            "robot_params = roleswitch_sim.nodes.robot_params:main",
            "transfer = roleswitch_sim.experiments.graph.transfer:main",
            "graph_learning = roleswitch_sim.experiments.graph.graph_learning:main",
            "sensitivity = roleswitch_sim.experiments.protocol.sensitivity:main",
            "second_stage = roleswitch_sim.experiments.protocol.second_stage:main",
            "twin = roleswitch_sim.experiments.graph.engine_twin:main",
            "recorder = roleswitch_sim.nodes.recorder:main",
            "operator = roleswitch_sim.nodes.operator_console:main",
            "bench = roleswitch_sim.tools.engine_bench:main",
            "tools = roleswitch_sim.tools.toolbox:main",
            "experiments = roleswitch_sim.experiments.protocol.command:main",
            "vision_bench = roleswitch_sim.vision.measure.detector_bench:main",
            "vision_agreement = roleswitch_sim.vision.measure.agreement:main",
        ],
    },
)
