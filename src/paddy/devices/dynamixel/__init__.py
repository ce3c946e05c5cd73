"""The throttle's Dynamixel MX-106 (DEVICES.md 3): packets (`packet`), control tables
(`control_table`), error bits (`faults`), the client over dynamixel-sdk (`client`) and the
codec's fuzzing (`fuzz`)."""
