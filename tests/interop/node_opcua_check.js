// Interoperability check of the OPC UA server with node-opcua, an independent stack.
// node node_opcua_check.js URL USER PASSWORD  (NODE_PATH: a node_modules with
// node-opcua-client); prints "RESULT <json>" of what it saw, exits 1 on failure.
const { OPCUAClient, AttributeIds, DataType, UserTokenType, ClientSubscription, ClientMonitoredItem, TimestampsToReturn } = require("node-opcua-client");
const [url, userName, password] = process.argv.slice(2);
(async () => {
  const out = {};
  const client = OPCUAClient.create({ endpointMustExist: false, connectionStrategy: { maxRetry: 1 } });
  await client.connect(url);
  const anon = await client.createSession();
  const ns = (await anon.readNamespaceArray()).indexOf("urn:capsule-plc:capsule-tracking");
  out.ns = ns;
  const br = await anon.browse("ns=0;i=85");
  out.objects = br.references.map(r => r.browseName.toString());
  const dv = await anon.read({ nodeId: `ns=${ns};s=pose.x_mm`, attributeId: AttributeIds.Value });
  out.pose_x = [dv.value.value, dv.statusCode.name, dv.sourceTimestamp && dv.sourceTimestamp.toISOString()];
  const arr = await anon.read({ nodeId: `ns=${ns};s=sensors.bz_mT`, attributeId: AttributeIds.Value });
  out.bz_len = arr.value.value.length;
  const dims = await anon.read({ nodeId: `ns=${ns};s=sensors.bz_mT`, attributeId: AttributeIds.ArrayDimensions });
  out.bz_dims = Array.from(dims.value.value || []);
  const eu = await anon.read({ nodeId: `ns=${ns};s=pose.x_mm/EngineeringUnits`, attributeId: AttributeIds.Value });
  out.eu = eu.value.value && eu.value.value.displayName.text;
  const w = await anon.write({ nodeId: `ns=${ns};s=tracker.deadband_mm`, attributeId: AttributeIds.Value, value: { value: { dataType: DataType.Double, value: 3.0 } } }).catch(e => e.message);
  out.anon_write = typeof w === "string" ? w : w.name;
  // subscription
  const sub = ClientSubscription.create(anon, { requestedPublishingInterval: 100, requestedMaxKeepAliveCount: 10, publishingEnabled: true });
  const mi = ClientMonitoredItem.create(sub, { nodeId: `ns=${ns};s=pose.x_mm`, attributeId: AttributeIds.Value }, { samplingInterval: 50, queueSize: 10 }, TimestampsToReturn.Both);
  let n = 0; mi.on("changed", () => n++);
  await new Promise(r => setTimeout(r, 2000));
  out.notifications_2s = n;
  await sub.terminate();
  await anon.close();
  const user = await client.createSession({ type: UserTokenType.UserName, userName, password });
  const codes = {};
  for (const [name, dt, v] of [["tracker.deadband_mm", DataType.Double, 3.0], ["tracker.deadband_mm", DataType.Int32, 3], ["tracker.lead_time_s", DataType.Double, 2.0], ["pose.x_mm", DataType.Double, 1.0]]) {
    const sc = await user.write({ nodeId: `ns=${ns};s=${name}`, attributeId: AttributeIds.Value, value: { value: { dataType: dt, value: v } } });
    codes[`${name}:${DataType[dt]}`] = sc.name;
  }
  out.user_writes = codes;
  const res = await user.call({ objectId: `ns=${ns};s=Plc/`, methodId: `ns=${ns};s=Plc/Stop`, inputArguments: [] });
  out.stop_call = res.statusCode.name;
  await new Promise(r => setTimeout(r, 1000));
  const st = await user.read({ nodeId: `ns=${ns};s=Diagnostics/PlcState`, attributeId: AttributeIds.Value });
  out.state_after_stop = st.value.value;
  const res2 = await user.call({ objectId: `ns=${ns};s=Plc/`, methodId: `ns=${ns};s=Plc/Start`, inputArguments: [] });
  out.start_call = res2.statusCode.name;
  await user.close();
  await client.disconnect();
  console.log("RESULT " + JSON.stringify(out));
})().catch(e => { console.error("FAILED", e); process.exit(1); });
