# Stand-in: the fields of Jazzy's object_recognition_msgs/msg/ObjectType (ros2 branch, 2.0.0).
# The key of a found object in the database db (db parameters as a JSON / YAML string).
string key
string db
