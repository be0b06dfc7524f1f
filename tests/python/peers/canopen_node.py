"""A CANopen node (canopen's LocalNode, python-can's slcan on a serial
port or pty) with a few CiA 402 objects: the independent device-side peer
of forcectl's SDO client. Usage: canopen_node.py PORT NODE. Prints
"ready" once it serves."""

import sys
import time

import canopen
from canopen import objectdictionary as odm

port, node_id = sys.argv[1], int(sys.argv[2])
od = odm.ObjectDictionary()


def var(name, index, sub, dtype, value, access="rw"):
    v = odm.ODVariable(name, index, sub)
    v.data_type = dtype
    v.access_type = access
    v.default = value
    od.add_object(v)


var("device type", 0x1000, 0, odm.UNSIGNED32, 0x00020192, "ro")
var("controlword", 0x6040, 0, odm.UNSIGNED16, 0)
var("statusword", 0x6041, 0, odm.UNSIGNED16, 0x0250, "ro")
var("modes of operation", 0x6060, 0, odm.INTEGER8, 0)
var("target position", 0x607A, 0, odm.INTEGER32, 0)

net = canopen.Network()
net.connect(interface="slcan", channel=port, bitrate=500000, sleep_after_open=0)
node = canopen.LocalNode(node_id, od)
net.add_node(node)
print("ready", flush=True)
try:
    while True:
        time.sleep(0.1)
finally:
    net.disconnect()
