//! Runtime of flexbody (formulations of the unified EOM, joints, integrators). Not yet built:
//! see issue "Runtime, part 1".
