"""The vehicles: the interface everything vehicle-specific sits behind (`base.Vehicle`), the
planar air-bearing vehicle (`planar`), the 6-DOF free flyer (`spatial`) and its rigid-body
dynamics (`rigid_body`), the SDF models (`models`), the registry by name (`registry`) and the arm's
grasp planning (`grasp`). The vehicles never import the leg solver: the solver asks them.
"""

from mission.exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "Vehicle": "mission.vehicles.base",
        "wrap_angle": "mission.vehicles.base",
        "make_vehicle": "mission.vehicles.registry",
        "VEHICLE_TYPES": "mission.vehicles.registry",
        "PlanarVehicle": "mission.vehicles.planar",
        "SpatialVehicle": "mission.vehicles.spatial",
        "RigidBodyModel": "mission.vehicles.rigid_body",
        "GraspPlanner": "mission.vehicles.grasp",
        "JointMotion": "mission.vehicles.joint_motion",
        "configure_parser": "mission.vehicles.models",
        "model_url": "mission.vehicles.models",
    },
)
