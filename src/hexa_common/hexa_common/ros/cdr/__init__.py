"""Every hand-packed CDR of the suite, one module per message type, each with its writer and its reader.

`layout`: the primitives (alignment, strings, sequences, the stamp of any stamped message);
`joint_state`: commands and rotor speeds; `stamped`: odometry, pose and IMU; `tf_message`: /tf.
rclpy's publish takes the bytes as they are, and a message the fast reader cannot read goes to
rclpy's deserialiser. The tests check each against rclpy's own serialisation, round trip, with
hypothesis-generated messages of the suite's layouts and of others.
"""
