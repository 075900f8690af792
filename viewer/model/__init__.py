"""The viewer's plain state, no GL: scene, camera, IK session, controls, layout."""
