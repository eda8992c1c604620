<?xml version="1.0" encoding="utf-8"?>
<!--
  Tinker (NanoLoong-Bipedal, TinkerV2), the project's own robot description.

  Figures: the Gewu/Unity-RL-Playground TinkerV2 URDF (link masses, CoMs, full inertia tensors,
  joint origins, axes, limits, effort and velocity), total mass 9.8772 kg. Differences from it:
  * collision: one primitive box per link, sized from the link's mesh bounding box (no meshes);
    the shank boxes stop 0.125 m below the knee axis, above the ankle;
  * J_R2 velocity is 20 rad/s (the source says -2, a typo; every other joint says 20);
  * no visual meshes (the simulator does not draw; the viewer draws the collision boxes).
  Frame: x forward, y left, z up. Axes are mirrored between the legs (left pitch/knee +y, left
  ankle -y; right pitch/knee -y, right ankle +y), so equal joint values give a mirror pose.
-->
<robot name="TinkerV2">
  <link name="base_link">
    <inertial>
      <origin xyz="0.0178944337663744 -0.00093463306868289 0.0748331810523643" rpy="0 0 0"/>
      <mass value="4.57774138134717"/>
      <inertia ixx="0.00997619620537727" ixy="0.000185736594245151" ixz="0.000239165385045545" iyy="0.0101647602057067" iyz="-3.82891709036051E-05" izz="0.0134835743703498"/>
    </inertial>
    <!-- torso: mesh bounding box -->
    <collision>
      <origin xyz="-0.00240 -0.00155 0.08135" rpy="0 0 0"/>
      <geometry><box size="0.3044 0.1891 0.4033"/></geometry>
    </collision>
  </link>
  <link name="L0_Link">
    <inertial>
      <origin xyz="0.000619769205169471 4.28151604508764E-05 -0.0528764094726772" rpy="0 0 0"/>
      <mass value="0.58733124626329"/>
      <inertia ixx="0.000679574527171378" ixy="6.35939752198051E-07" ixz="-2.0060892817643E-06" iyy="0.000388521985922983" iyz="7.1926569574311E-08" izz="0.000394111295800482"/>
    </inertial>
    <collision>
      <origin xyz="-0.00110 -0.00010 -0.05120" rpy="0 0 0"/>
      <geometry><box size="0.0428 0.0958 0.1014"/></geometry>
    </collision>
  </link>
  <joint name="J_L0" type="revolute">
    <origin xyz="-0.00278702337361966 0.0535421210696406 0.0543809168420918" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="L0_Link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="12" velocity="20"/>
  </joint>
  <link name="L1_Link">
    <inertial>
      <origin xyz="-0.00347151881152866 0.0341575846694437 -0.00920419492600857" rpy="0 0 0"/>
      <mass value="0.0295520918102822"/>
      <inertia ixx="2.01156400754398E-05" ixy="2.92602730787641E-06" ixz="-7.5728068391138E-07" iyy="9.0972120672696E-06" iyz="3.46756313666971E-06" izz="1.70589627206504E-05"/>
    </inertial>
    <collision>
      <origin xyz="-0.01295 0.01910 -0.00930" rpy="0 0 0"/>
      <geometry><box size="0.0493 0.0788 0.0592"/></geometry>
    </collision>
  </link>
  <joint name="J_L1" type="revolute">
    <origin xyz="0.0169583087519197 0 -0.0539165400466407" rpy="0 0 0"/>
    <parent link="L0_Link"/>
    <child link="L1_Link"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.38" upper="0.46" effort="20" velocity="20"/>
  </joint>
  <link name="L2_Link">
    <inertial>
      <origin xyz="-0.000792135254140541 0.0178195414064007 -0.0737981945599542" rpy="0 0 0"/>
      <mass value="1.34863079294358"/>
      <inertia ixx="0.00129423620859394" ixy="-1.85263110266146E-07" ixz="-1.27422385452911E-05" iyy="0.00198392551017764" iyz="-1.28973793205041E-06" izz="0.000901841491075365"/>
    </inertial>
    <collision>
      <origin xyz="0.00000 0.01950 -0.07375" rpy="0 0 0"/>
      <geometry><box size="0.0960 0.0400 0.2431"/></geometry>
    </collision>
  </link>
  <joint name="J_L2" type="revolute">
    <origin xyz="-0.0129583087519198 0.0590007505314893 -0.0143127727180286" rpy="0 0 0"/>
    <parent link="L1_Link"/>
    <child link="L2_Link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="1.57" effort="20" velocity="20"/>
  </joint>
  <link name="L3_Link">
    <inertial>
      <origin xyz="1.3565592151224E-05 0.00733283731110598 -0.117529876985569" rpy="0 0 0"/>
      <mass value="0.511662162049908"/>
      <inertia ixx="0.000485296554432504" ixy="-1.71679126634948E-09" ixz="-2.42680527573449E-08" iyy="0.000609653926510502" iyz="5.58458565392703E-07" izz="0.000168053591623036"/>
    </inertial>
    <!-- shank: mesh box cut 0.125 m below the knee axis (the full box reaches 0.038 m below the ankle axis and props the crouch on its corner) -->
    <collision>
      <origin xyz="0.00000 0.00725 -0.05080" rpy="0 0 0"/>
      <geometry><box size="0.0760 0.0365 0.1484"/></geometry>
    </collision>
  </link>
  <joint name="J_L3" type="revolute">
    <origin xyz="0 0 -0.147377804213192" rpy="0 0 0"/>
    <parent link="L2_Link"/>
    <child link="L3_Link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.35" upper="0" effort="20" velocity="20"/>
  </joint>
  <link name="L4_Link_ankle">
    <inertial>
      <origin xyz="0.0117863202636286 -0.00675301796723446 -0.0296425341951533" rpy="0 0 0"/>
      <mass value="0.171742642400329"/>
      <inertia ixx="4.69796361260103E-05" ixy="3.58942527245827E-06" ixz="3.63378049236402E-06" iyy="0.00031529935173686" iyz="-5.96118916541942E-06" izz="0.000323352159821171"/>
    </inertial>
    <!-- foot: sole 0.142 x 0.048 m, 0.0507 m below the ankle axis -->
    <collision>
      <origin xyz="0.01150 -0.01100 -0.01285" rpy="0 0 0"/>
      <geometry><box size="0.1422 0.0480 0.0757"/></geometry>
    </collision>
  </link>
  <joint name="J_L4_ankle" type="revolute">
    <origin xyz="0 0.025 -0.140491430443831" rpy="0 0 0"/>
    <parent link="L3_Link"/>
    <child link="L4_Link_ankle"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0" upper="1.0" effort="12" velocity="20"/>
  </joint>
  <link name="R0_Link">
    <inertial>
      <origin xyz="0.000619769205169526 -6.07775202541311E-05 -0.0528236124064479" rpy="0 0 0"/>
      <mass value="0.58733124626329"/>
      <inertia ixx="0.000679574527171378" ixy="-6.95389569453526E-07" ixz="-1.16326410758144E-06" iyy="0.000388521985922983" iyz="7.19265695742674E-08" izz="0.000394111295800482"/>
    </inertial>
    <collision>
      <origin xyz="-0.00110 -0.00010 -0.05120" rpy="0 0 0"/>
      <geometry><box size="0.0428 0.0958 0.1014"/></geometry>
    </collision>
  </link>
  <joint name="J_R0" type="revolute">
    <origin xyz="-0.00278702337361965 -0.0531841074625105 0.0543809168420918" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="R0_Link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="12" velocity="20"/>
  </joint>
  <link name="R1_Link">
    <inertial>
      <origin xyz="-0.00347133024262597 -0.0341566777523875 -0.00920405467827518" rpy="0 0 0"/>
      <mass value="0.0295512148321899"/>
      <inertia ixx="2.01147034015531E-05" ixy="-2.92579733230185E-06" ixz="-7.57225383653936E-07" iyy="9.09689290569061E-06" iyz="-3.46737453335564E-06" izz="1.70580091817486E-05"/>
    </inertial>
    <collision>
      <origin xyz="-0.01295 -0.01910 -0.00930" rpy="0 0 0"/>
      <geometry><box size="0.0491 0.0788 0.0592"/></geometry>
    </collision>
  </link>
  <joint name="J_R1" type="revolute">
    <origin xyz="0.0169583087519198 0 -0.053916540046641" rpy="0 0 0"/>
    <parent link="R0_Link"/>
    <child link="R1_Link"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.38" upper="0.47" effort="20" velocity="20"/>
  </joint>
  <link name="R2_Link">
    <inertial>
      <origin xyz="-0.000791327152038057 -0.017840429336755 -0.0737102344146051" rpy="0 0 0"/>
      <mass value="1.35023879878918"/>
      <inertia ixx="0.00129479680110982" ixy="1.89336231984024E-07" ixz="1.35803711649529E-05" iyy="0.00198470814459091" iyz="-1.19385818429248E-06" izz="0.000902063763780103"/>
    </inertial>
    <collision>
      <origin xyz="0.00000 -0.01950 -0.07375" rpy="0 0 0"/>
      <geometry><box size="0.0960 0.0400 0.2431"/></geometry>
    </collision>
  </link>
  <joint name="J_R2" type="revolute">
    <origin xyz="-0.0129583087519198 -0.0590000000000028 -0.0143127727180283" rpy="0 0 0"/>
    <parent link="R1_Link"/>
    <child link="R2_Link"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.57" upper="1.57" effort="20" velocity="20"/>
  </joint>
  <link name="R3_Link">
    <inertial>
      <origin xyz="2.24016018366552E-05 -0.00733283731110604 -0.117588847907357" rpy="0 0 0"/>
      <mass value="0.511662162049908"/>
      <inertia ixx="0.000485296554432505" ixy="1.48394863970784E-08" ixz="2.42680527576866E-08" iyy="0.000609653926510502" iyz="-4.96193628462751E-07" izz="0.000168053591623037"/>
    </inertial>
    <!-- shank: cut as the left one -->
    <collision>
      <origin xyz="0.00000 -0.00725 -0.05080" rpy="0 0 0"/>
      <geometry><box size="0.0760 0.0365 0.1484"/></geometry>
    </collision>
  </link>
  <joint name="J_R3" type="revolute">
    <origin xyz="0 0 -0.147377804213191" rpy="0 0 0"/>
    <parent link="R2_Link"/>
    <child link="R3_Link"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="2.35" effort="20" velocity="20"/>
  </joint>
  <link name="R4_Link_ankle">
    <inertial>
      <origin xyz="0.0117863516971428 0.0067411300754258 -0.029642535317858" rpy="0 0 0"/>
      <mass value="0.171742666232763"/>
      <inertia ixx="4.69796161317897E-05" ixy="-3.58933787419611E-06" ixz="3.63376040147767E-06" iyy="0.0003152992119871" iyz="5.96118703057626E-06" izz="0.000323352048617114"/>
    </inertial>
    <!-- foot: mirrored -->
    <collision>
      <origin xyz="0.01150 0.01100 -0.01285" rpy="0 0 0"/>
      <geometry><box size="0.1422 0.0480 0.0757"/></geometry>
    </collision>
  </link>
  <joint name="J_R4_ankle" type="revolute">
    <origin xyz="0 -0.025 -0.14049" rpy="0 0 0"/>
    <parent link="R3_Link"/>
    <child link="R4_Link_ankle"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" effort="12" velocity="20"/>
  </joint>
</robot>
