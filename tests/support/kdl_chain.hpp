// Test and benchmark support: an orocos-kdl chain built from the same URDF through
// urdfdom, as an independent kinematics to check uampc's own against.
#pragma once
