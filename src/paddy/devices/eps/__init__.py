"""The electric power steering (EPS) on CAN: its DBC message set with a rolling counter and a
checksum (`protocol`), and the host's side of it, from vehicle command to EPS command and
from board status to wheel angle (`steering`)."""
