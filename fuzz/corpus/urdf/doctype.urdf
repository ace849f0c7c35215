<?xml version="1.0"?>
<!DOCTYPE robot [<!ENTITY r "0.5">]>
<!-- a comment -->
<robot name="d"><link name="a"><collision><geometry><sphere radius="&r;"/></geometry></collision></link><![CDATA[text]]></robot>
